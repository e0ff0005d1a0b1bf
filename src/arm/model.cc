#include <armsim/arm/model.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include <armsim/core/errors.h>
#include <armsim/arm/kinematics.h>
#include <armsim/arm/motor.h>

namespace armsim {

namespace {

std::string name_of(const mjModel* m, mjtObj type, int id) {
  const char* name = mj_id2name(m, type, id);
  return name ? fmt::format("'{}'", name) : fmt::format("#{}", id);
}

// What the run loop and every controller assume of an arm, checked once so that a wrong model is
// refused with the element named rather than simulated wrongly: n hinge joints in one chain,
// motor i driving joint i, a positive finite timestep, sane joint ranges. Every violation is
// recorded (armsim check lists them all); the loader refuses the model with the first.
void check_arm_structure(const mjModel* m, std::vector<ArmViolation>& out) {
  const auto violation = [&](std::string what, std::string fix) { out.push_back({std::move(what), std::move(fix)}); };
  const std::string import_fix = "armsim arm import FILE --out ARM.xml replaces the actuators by one DC motor per joint";
  if (!(std::isfinite(m->opt.timestep) && m->opt.timestep > 0 && m->opt.timestep <= kMaxTimestep))
    violation(fmt::format("<option timestep>: must be in (0, {}] s (got {})", kMaxTimestep, m->opt.timestep),
              "set <option timestep=\"0.001\"/>");
  for (int j = 0; j < m->njnt; ++j)
    if (m->jnt_type[j] != mjJNT_HINGE)
      violation("joint " + name_of(m, mjOBJ_JOINT, j) + ": every joint must be a hinge",
                "armsim drives hinge joints only: make it type=\"hinge\" or remove it (a free base, a slide or a gripper)");
  for (int j = 0; j < m->njnt; ++j) {
    int motors = 0;
    std::string names;
    for (int i = 0; i < m->nu; ++i)
      if (m->actuator_trntype[i] == mjTRN_JOINT && m->actuator_trnid[2 * i] == j)
        ++motors, names += (names.empty() ? ": actuator " : ", actuator ") + name_of(m, mjOBJ_ACTUATOR, i);
    if (motors != 1)
      violation(fmt::format("joint {}: driven by {} motors{} (one <general> motor per joint, in joint order)",
                            name_of(m, mjOBJ_JOINT, j), motors, names), import_fix);
  }
  if (m->nu < 1 || m->nu != m->njnt)
    violation(fmt::format("need one hinge joint per actuator (found {} joints, {} actuators)", m->njnt, m->nu),
              m->njnt < 1 ? "the arm needs at least one hinge joint" : import_fix);
  for (int j = 0; j < m->njnt; ++j) {
    const std::string joint = "joint " + name_of(m, mjOBJ_JOINT, j);
    if (m->jnt_limited[j]) {
      const double lo = m->jnt_range[2 * j], hi = m->jnt_range[2 * j + 1];
      if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi))
        violation(fmt::format("{}: range must be finite with lower < upper (got {} {})", joint, lo, hi),
                  "give the joint its stops, range=\"LOWER UPPER\"");
    }
    const int dof = m->jnt_dofadr[j];
    if (!(std::isfinite(m->dof_armature[dof]) && m->dof_armature[dof] >= 0 && std::isfinite(m->dof_damping[dof]) &&
          m->dof_damping[dof] >= 0 && std::isfinite(m->dof_frictionloss[dof]) && m->dof_frictionloss[dof] >= 0))
      violation(joint + ": armature, damping and frictionloss must be finite and >= 0", "set them >= 0 on the joint");
    // One chain: each joint's body lies below the previous joint's body.
    if (j > 0) {
      int b = m->jnt_bodyid[j];
      while (b > 0 && b != m->jnt_bodyid[j - 1]) b = m->body_parentid[b];
      if (b != m->jnt_bodyid[j - 1] || m->jnt_bodyid[j] == m->jnt_bodyid[j - 1])
        violation(fmt::format("{}: joints must form one chain, each in a body below the previous joint's "
                              "(joint {} is not)", joint, name_of(m, mjOBJ_JOINT, j - 1)),
                  "armsim drives one serial chain: one joint per body, each body inside the previous joint's");
    }
  }
  for (int i = 0; i < m->nu; ++i) {
    if (m->actuator_trntype[i] != mjTRN_JOINT || m->actuator_trnid[2 * i] != i)
      violation(fmt::format(
          "actuator {}: motor {} must drive joint {} (joint {} of the chain); it drives {}",
          name_of(m, mjOBJ_ACTUATOR, i), i + 1, i < m->njnt ? name_of(m, mjOBJ_JOINT, i) : "#" + std::to_string(i), i + 1,
          m->actuator_trntype[i] == mjTRN_JOINT ? "joint " + name_of(m, mjOBJ_JOINT, m->actuator_trnid[2 * i]) : "no joint"),
          "list the motors in the <actuator> section in joint order");
  }
  for (int b = 0; b < m->nbody; ++b)
    if (!(std::isfinite(m->body_mass[b]) && m->body_mass[b] >= 0))
      violation(fmt::format("body {}: mass must be finite and >= 0", name_of(m, mjOBJ_BODY, b)), "fix the body's <inertial mass>");
}

// Every actuator must be an armature DC motor with sane parameters (motor.h).
void check_motors(const mjModel* m, std::vector<ArmViolation>& out) {
  for (int i = 0; i < m->nu; ++i) try {
      motor_params(m, i);
    } catch (const std::invalid_argument& e) {
      out.push_back({e.what(), "armsim arm import FILE --out ARM.xml sizes DC motors from the joints' limits "
                               "(docs/arms.md: gaintype=\"user\" biastype=\"user\" gainprm=\"Ra KE KT Bm 1\")"});
    }
}

// The site "ee" (what the metrics measure) and the body "payload" (what events load) must be
// carried by the last joint's body or a body below it: the whole chain moves them.
void check_end_effector(const mjModel* m, std::vector<ArmViolation>& out) {
  if (m->njnt < 1) return;  // no chain: reported above
  const int last = m->jnt_bodyid[m->njnt - 1];
  auto below_last = [&](int body) {
    while (body > 0 && body != last) body = m->body_parentid[body];
    return body == last;
  };
  const std::string last_joint = name_of(m, mjOBJ_JOINT, m->njnt - 1);
  const std::string import_fix = "armsim arm import FILE --out ARM.xml [--ee BODY|SITE] adds it";
  const int ee = mj_name2id(m, mjOBJ_SITE, "ee");
  if (ee < 0)
    out.push_back({"model has no site 'ee' (the end-effector point the metrics measure)",
                   "add <site name=\"ee\"/> at the tool point of joint " + last_joint + "'s body; or " + import_fix});
  else if (!below_last(m->site_bodyid[ee]))
    out.push_back({fmt::format("site 'ee': must be on joint {}'s body or below it (the end of the chain)", last_joint),
                   "move the site into joint " + last_joint + "'s body"});
  const int payload = mj_name2id(m, mjOBJ_BODY, "payload");
  if (payload < 0)
    out.push_back({"model has no body 'payload'",
                   "add <body name=\"payload\"> (massless, at the 'ee' site) to joint " + last_joint + "'s body; or " + import_fix});
  else if (!below_last(payload))
    out.push_back({fmt::format("body 'payload': must be joint {}'s body or below it (the end of the chain)", last_joint),
                   "move the body into joint " + last_joint + "'s body"});
}

}  // namespace

ModelPtr load_arm_model(const std::string& path) {
  install_motor_callbacks();
  check_path_text(path, "model file");
  if (!std::filesystem::is_regular_file(path)) throw InputError(path + ": no such model file");
  char error[1024] = "";
  ModelPtr m(mj_loadXML(path.c_str(), nullptr, error, sizeof(error)));
  if (!m) throw InputError(fmt::format("{}: MJCF error: {}", path, error));
  const std::vector<ArmViolation> violations = arm_contract_violations(m.get());
  if (!violations.empty()) throw InputError(fmt::format("{}: {}", path, violations.front().what));
  return m;
}

std::vector<ArmViolation> arm_contract_violations(const mjModel* m) {
  std::vector<ArmViolation> out;
  check_arm_structure(m, out);
  check_motors(m, out);
  check_end_effector(m, out);
  return out;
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

const std::vector<ParameterErrors::Field>& ParameterErrors::fields() {
  static const std::vector<Field> f = {
      {"link_mass_scale", &ParameterErrors::link_mass_scale, "mass and inertia of the body each joint moves", 0, 10, false},
      {"link_length_scale", &ParameterErrors::link_length_scale, "offsets within each link (child bodies, sites, centre of mass)", 0.5, 2, false},
      {"ra_scale", &ParameterErrors::ra_scale, "each motor's armature resistance Ra", 0, 10, false},
      {"ke_scale", &ParameterErrors::ke_scale, "each motor's back-EMF constant KE", 0, 10, false},
      {"kt_scale", &ParameterErrors::kt_scale, "each motor's torque constant KT", 0, 10, false},
      {"bm_scale", &ParameterErrors::bm_scale, "each motor's viscous friction Bm", 0, 10, true},
      {"jm_scale", &ParameterErrors::jm_scale, "each motor's rotor inertia Jm (the joint armature)", 0, 10, false},
      {"viscous_friction_scale", &ParameterErrors::viscous_friction_scale, "each joint's viscous friction (damping)", 0, 10, true},
      {"dry_friction_scale", &ParameterErrors::dry_friction_scale, "each joint's dry friction (frictionloss)", 0, 10, true},
  };
  return f;
}

namespace {

// The joint whose link body b belongs to: its own joint, else its nearest jointed ancestor's (-1
// for the base, before the first joint).
int link_of_body(const mjModel* m, int b) {
  for (; b > 0; b = m->body_parentid[b])
    if (m->body_jntnum[b] > 0) return m->body_jntadr[b];
  return -1;
}

}  // namespace

void ParameterErrors::apply(mjModel* m) const {
  for (const Field& f : fields())
    if ((this->*f.values).size() != 0 && (this->*f.values).size() != m->njnt)
      throw std::invalid_argument(fmt::format("{}: {} entries for an arm of {} joints", f.key, (this->*f.values).size(), m->njnt));
  const auto factor = [](const Eigen::VectorXd& v, int i) { return v.size() ? v[i] : 1.0; };
  for (int i = 0; i < m->njnt; ++i) {
    const int b = m->jnt_bodyid[i], dof = m->jnt_dofadr[i];
    m->body_mass[b] *= factor(link_mass_scale, i);
    for (int k = 0; k < 3; ++k) m->body_inertia[3 * b + k] *= factor(link_mass_scale, i);
    m->dof_armature[dof] *= factor(jm_scale, i);
    m->dof_damping[dof] *= factor(viscous_friction_scale, i);
    m->dof_frictionloss[dof] *= factor(dry_friction_scale, i);
  }
  for (int a = 0; a < m->nu; ++a) {  // motor a drives joint a (the arm contract)
    mjtNum* p = m->actuator_gainprm + a * mjNGAIN;
    p[0] *= factor(ra_scale, a);
    p[1] *= factor(ke_scale, a);
    p[2] *= factor(kt_scale, a);
    p[3] *= factor(bm_scale, a);
  }
  if (link_length_scale.size() == 0) return;
  for (int b = 1; b < m->nbody; ++b) {
    const int own = link_of_body(m, b), parent = link_of_body(m, m->body_parentid[b]);
    if (parent >= 0)
      for (int k = 0; k < 3; ++k) m->body_pos[3 * b + k] *= link_length_scale[parent];
    if (own >= 0)
      for (int k = 0; k < 3; ++k) m->body_ipos[3 * b + k] *= link_length_scale[own];
  }
  for (int s = 0; s < m->nsite; ++s)
    if (const int link = link_of_body(m, m->site_bodyid[s]); link >= 0)
      for (int k = 0; k < 3; ++k) m->site_pos[3 * s + k] *= link_length_scale[link];
}

ModelPtr copy_model(const mjModel* m) { return ModelPtr(mj_copyModel(nullptr, m)); }
DataPtr make_data(const mjModel* m) { return DataPtr(mj_makeData(m)); }

std::vector<std::string> arm_warnings(const mjModel* m) {
  std::vector<std::string> out;
  bool drawn = false;
  for (int g = 0; g < m->ngeom; ++g) drawn = drawn || (m->geom_bodyid[g] > 0 && m->geom_group[g] < kDrawnGeomGroups);
  if (!drawn && m->nbody > 1)
    out.push_back(fmt::format("no geom of the arm's bodies is in a drawn group (armsim draws geom groups 0-{}): the arm "
                              "is invisible in videos; set group=\"0\" on its collision geoms", kDrawnGeomGroups - 1));
  for (int a = 0; a < m->nu; ++a)
    if (m->actuator_forcelimited[a])
      out.push_back(fmt::format("actuator {}: forcerange clips the motor's torque, which no controller knows of; remove "
                                "it (the voltage limit bounds the torque)", name_of(m, mjOBJ_ACTUATOR, a)));
  if (m->opt.timestep != 0.001)
    out.push_back(fmt::format("timestep {} s: the shipped controllers sample at 1 ms, a multiple of the timestep; set "
                              "<option timestep=\"0.001\"/>", m->opt.timestep));
  std::vector<MotorParams> motors;
  try {
    motors = motor_params(m);
  } catch (const std::exception&) {
    return out;  // not armsim's motors: the contract's violations say so
  }
  for (int j = 0; j < m->njnt && j < static_cast<int>(motors.size()); ++j) {
    const double back_emf = motors[j].joint_damping(), damping = m->dof_damping[m->jnt_dofadr[j]];
    if (damping > kServoDampingFraction * back_emf)
      out.push_back(fmt::format("joint {}: damping {} N m s/rad is {:.1f}x the motor's back-EMF damping {:.4g}: a servo's "
                                "D term rather than friction? (docs/own-arm.md)",
                                name_of(m, mjOBJ_JOINT, j), damping, damping / back_emf, back_emf));
  }
  return out;
}

}  // namespace armsim
