#include "model.h"

#include <fmt/format.h>

#include <filesystem>

#include "errors.h"
#include "kinematics.h"
#include "motor.h"

namespace armsim {

ModelPtr load_arm_model(const std::string& path) {
  install_motor_callbacks();
  if (!std::filesystem::is_regular_file(path)) throw InputError(path + ": no such model file");
  char error[1024] = "";
  ModelPtr m(mj_loadXML(path.c_str(), nullptr, error, sizeof(error)));
  if (!m) throw InputError(fmt::format("{}: MJCF error: {}", path, error));
  try {
    if (m->nu < 1 || m->nu != m->njnt || m->nq != m->nu || m->nv != m->nu)
      throw std::invalid_argument(fmt::format(
          "need one hinge joint per actuator (found {} joints, {} actuators)", m->njnt, m->nu));
    for (int j = 0; j < m->njnt; ++j)
      if (m->jnt_type[j] != mjJNT_HINGE) throw std::invalid_argument("every joint must be a hinge");
    motor_params(m.get());
    arm_geometry(m.get());
    if (mj_name2id(m.get(), mjOBJ_BODY, "payload") < 0)
      throw std::invalid_argument("model has no body 'payload'");
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: {}", path, e.what()));
  }
  return m;
}

void set_payload_mass(mjModel* m, double kg) {
  const int body = mj_name2id(m, mjOBJ_BODY, "payload");
  const int geom = mj_name2id(m, mjOBJ_GEOM, "payload");
  const double radius = geom >= 0 ? m->geom_size[3 * geom] : 0.04;
  // The inertia of a solid sphere: it matters little next to the arm's, but keeps M regular.
  const double inertia = 0.4 * kg * radius * radius;
  m->body_mass[body] = kg;
  for (int k = 0; k < 3; ++k) m->body_inertia[3 * body + k] = inertia;
  if (geom >= 0) m->geom_rgba[4 * geom + 3] = kg > 0 ? 1.0f : 0.0f;
}

void scale_link_masses(mjModel* m, const Eigen::Vector3d& scale) {
  const char* bodies[3] = {"waist", "upper_arm", "forearm"};
  for (int i = 0; i < 3; ++i) {
    const int b = mj_name2id(m, mjOBJ_BODY, bodies[i]);
    m->body_mass[b] *= scale[i];
    for (int k = 0; k < 3; ++k) m->body_inertia[3 * b + k] *= scale[i];
  }
}

ModelPtr copy_model(const mjModel* m) { return ModelPtr(mj_copyModel(nullptr, m)); }
DataPtr make_data(const mjModel* m) { return DataPtr(mj_makeData(m)); }

}  // namespace armsim
