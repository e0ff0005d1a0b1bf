// Owning handles for MuJoCo's immutable model and mutable data, and loading with validation.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace armsim {

struct ModelDeleter { void operator()(mjModel* m) const { mj_deleteModel(m); } };
struct DataDeleter { void operator()(mjData* d) const { mj_deleteData(d); } };
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// Coarsest physics timestep accepted (s): the joint stops and the 1 kHz controllers need fine steps.
constexpr double kMaxTimestep = 0.01;

// Loads an MJCF file and checks that it is an arm armsim can drive (models/README.md): one hinge
// joint per DC-motor actuator in one chain, motor i driving joint i, a timestep in (0, kMaxTimestep],
// finite joint ranges and motor parameters, a site "ee" and a body "payload" at the chain's end. Throws InputError naming the file and the
// element (MuJoCo's own parser message for malformed XML). Installs the motor callbacks.
ModelPtr load_arm_model(const std::string& path);
// One way a model breaks that contract, with what to change.
struct ArmViolation {
  std::string what, fix;
};
// Every violation of the contract, in the order load_arm_model checks them (it throws the first):
// `armsim check ARM.xml` lists them all. Empty: the model is an arm armsim can drive.
std::vector<ArmViolation> arm_contract_violations(const mjModel* m);
// Joint damping above this fraction of the motor's back-EMF damping is a servo's D term, not friction.
constexpr double kServoDampingFraction = 0.1;
// The geom groups armsim's renderer draws (it keeps MuJoCo's default visual options: 0, 1 and 2).
constexpr int kDrawnGeomGroups = 3;
// What an arm may legally have but what defeats armsim's motor model or its pictures, each with
// its fix: a forcerange on a motor (a torque clip no controller knows of), servo-sized joint
// damping, no geom in a drawn group, a timestep other than 1 ms. `armsim check ARM.xml` prints
// them, and a scene's warnings carry them.
std::vector<std::string> arm_warnings(const mjModel* m);
ModelPtr copy_model(const mjModel* m);
// Sets the mass of body "payload" (a solid sphere of its geom's radius) and shows or hides its
// geom; derived quantities are refreshed by the caller's next mj_setConst / mj_forward.
void set_payload_mass(mjModel* m, double kg);
// How the simulated truth differs from the nominal model (a scene's [plant], an event's, or the
// plant that training data is recorded on): factors on the model's values, one per joint (motor i
// drives joint i); empty means 1. Link i is the body joint i moves with the jointless bodies below it.
struct ParameterErrors {
  Eigen::VectorXd link_mass_scale;    // mass and rotational inertia of the body joint i moves
  Eigen::VectorXd link_length_scale;  // offsets within link i: child bodies, sites, centre of mass
  Eigen::VectorXd ra_scale, ke_scale, kt_scale, bm_scale;  // motor i's Ra, KE, KT, Bm (gainprm)
  Eigen::VectorXd jm_scale;                // motor i's rotor inertia: joint i's armature, Jm n^2
  Eigen::VectorXd viscous_friction_scale;  // joint i's damping
  Eigen::VectorXd dry_friction_scale;      // joint i's frictionloss

  // Each field by its scene key, for readers and messages.
  struct Field {
    const char* key;
    Eigen::VectorXd ParameterErrors::*values;
    const char* what;  // what it scales, for the scene README and messages
    // The physical range of a factor: [min, max], or (0, max] for min = 0 when zero is not allowed.
    double min, max;
    bool zero_allowed;
  };
  static const std::vector<Field>& fields();
  // Scales m's values in place; throws std::invalid_argument on a size that is not the model's.
  // A factor of 1 leaves the value's bits unchanged.
  void apply(mjModel* m) const;
};
DataPtr make_data(const mjModel* m);

}  // namespace armsim
