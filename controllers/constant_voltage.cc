#include <armsim/controllers/constant_voltage.h>

#include <fmt/format.h>

namespace armsim {

ConstantVoltageController::ConstantVoltageController(const ControllerSetup& setup)
    : sample_time_(setup.params.number(kMillisecondSampleTime)),
      volts_(setup.params.vector("volts", Eigen::VectorXd::Zero(setup.motors.size()),
                                 Range::between(-setup.voltage_limit, setup.voltage_limit))) {}

}  // namespace armsim
