#include <armsim/import/arm_import.h>

#include <fmt/format.h>
#include <tinyxml2.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <sstream>

#include <armsim/arm/arm_kinematics.h>
#include <armsim/config/config.h>
#include <armsim/core/errors.h>
#include <armsim/core/staging.h>
#include <armsim/core/text.h>
#include <armsim/core/units.h>
#include <armsim/scene/scene.h>

namespace armsim {

namespace fs = std::filesystem;
using tinyxml2::XMLDocument;
using tinyxml2::XMLElement;

MotorParams size_motor(double torque_limit, double speed_limit, double bus_voltage) {
  if (!(torque_limit > 0 && speed_limit > 0 && bus_voltage > 0))
    throw std::invalid_argument("size_motor: torque limit, speed limit and bus voltage must be > 0");
  const double stall = kStallTorquePerTorqueLimit * torque_limit, no_load = kNoLoadSpeedPerSpeedLimit * speed_limit;
  MotorParams p;
  p.gear = std::clamp(std::round(kMotorNoLoadSpeed / no_load), 1.0, 1e5);
  p.KE = p.KT = bus_voltage / (no_load * p.gear);  // no-load speed V / (KE n)
  p.Ra = p.gear * p.KT * bus_voltage / stall;       // stall torque n KT V / Ra
  p.Bm = 0;
  p.Jm = kMechanicalTimeConstant * p.KT * p.KE / p.Ra;
  return p;
}

namespace {

// The MuJoCo loader's XML (a file on disk read through a one-file VFS holding `text` under the
// name `path`, so that meshes and includes resolve relative to path's folder).
ModelPtr compile_xml(const std::string& path, const std::string& text, std::string& error) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), path.c_str(), static_cast<int>(text.size())) != 0) {
    error = "cannot hold the file in memory";
    return nullptr;
  }
  const int id = mj_findFileVFS(vfs.get(), path.c_str());
  std::memcpy(vfs->filedata[id], text.data(), text.size());
  char message[1024] = "";
  ModelPtr m(mj_loadXML(path.c_str(), vfs.get(), message, sizeof(message)));
  mj_deleteVFS(vfs.get());
  error = message;
  return m;
}

std::string to_text(const XMLDocument& doc) {
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return printer.CStr();
}

void parse_xml(XMLDocument& doc, const std::string& path, const std::string& text) {
  if (doc.Parse(text.c_str(), text.size()) != tinyxml2::XML_SUCCESS)
    throw InputError(fmt::format("{}: not an XML file ({}, line {})", path, doc.ErrorName(), doc.ErrorLineNum()));
  const XMLElement* root = doc.RootElement();
  const std::string tag = root ? root->Name() : "";
  if (tag != "mujoco" && tag != "robot")
    throw InputError(fmt::format("{}: not an arm: the root element is <{}>, not <mujoco> (MJCF) or <robot> (URDF)", path, tag));
}

std::string attr(const XMLElement* e, const char* name) {
  const char* v = e->Attribute(name);
  return v ? v : "";
}

std::string label(const mjModel* m, mjtObj type, int id) {
  const char* name = mj_id2name(m, type, id);
  return name && *name ? fmt::format("'{}'", name) : fmt::format("#{}", id);
}

template <class F>
void for_each_element(XMLElement* e, const F& f) {
  for (XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
    f(c);
    for_each_element(c, f);
  }
}

bool loadable_mesh(const fs::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return (ext == ".stl" || ext == ".obj" || ext == ".msh") && fs::is_regular_file(file);
}

// Drops every geom whose mesh file is missing (or of a format MuJoCo 2.2.2 cannot read), naming each.
void drop_missing_meshes_mjcf(XMLDocument& doc, const fs::path& dir, std::vector<std::string>& warnings) {
  XMLElement* root = doc.RootElement();
  std::string meshdir;
  for (XMLElement* c = root->FirstChildElement("compiler"); c; c = c->NextSiblingElement("compiler")) {
    if (c->Attribute("assetdir") && meshdir.empty()) meshdir = attr(c, "assetdir");
    if (c->Attribute("meshdir")) meshdir = attr(c, "meshdir");
  }
  std::map<std::string, std::string> missing;  // mesh name -> file
  for (XMLElement* asset = root->FirstChildElement("asset"); asset; asset = asset->NextSiblingElement("asset"))
    for (XMLElement* mesh = asset->FirstChildElement("mesh"); mesh;) {
      XMLElement* next = mesh->NextSiblingElement("mesh");
      const std::string file = attr(mesh, "file");
      if (!file.empty()) {
        const fs::path p = fs::path(file).is_absolute() ? fs::path(file) : dir / meshdir / file;
        if (!loadable_mesh(p)) {
          std::string name = attr(mesh, "name");
          if (name.empty()) name = fs::path(file).stem().string();  // MuJoCo names a mesh after its file
          missing[name] = p.string();
          asset->DeleteChild(mesh);
        }
      }
      mesh = next;
    }
  if (missing.empty()) return;
  std::vector<XMLElement*> doomed;
  for_each_element(root, [&](XMLElement* e) {
    if (std::strcmp(e->Name(), "geom") == 0 && missing.count(attr(e, "mesh"))) doomed.push_back(e);
  });
  for (XMLElement* g : doomed) {
    const XMLElement* body = g->Parent()->ToElement();
    warnings.push_back(fmt::format("geom {}in body '{}' dropped: mesh '{}' has no loadable file ({})",
                                   g->Attribute("name") ? "'" + attr(g, "name") + "' " : "",
                                   body ? attr(body, "name") : "", attr(g, "mesh"), missing[attr(g, "mesh")]));
    g->Parent()->DeleteChild(g);
  }
}

// URDF: <visual>/<collision> with a mesh MuJoCo cannot load are dropped; the joints' effort and
// velocity limits are read; static links (a tool frame on a fixed joint) are kept as bodies.
struct UrdfLimits {
  std::map<std::string, double> effort, velocity;
};

UrdfLimits prepare_urdf(XMLDocument& doc, const fs::path& dir, std::vector<std::string>& warnings) {
  XMLElement* robot = doc.RootElement();
  UrdfLimits limits;
  for (XMLElement* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint"))
    if (const XMLElement* limit = j->FirstChildElement("limit")) {
      if (limit->DoubleAttribute("effort") > 0) limits.effort[attr(j, "name")] = limit->DoubleAttribute("effort");
      if (limit->DoubleAttribute("velocity") > 0) limits.velocity[attr(j, "name")] = limit->DoubleAttribute("velocity");
    }
  for (XMLElement* link = robot->FirstChildElement("link"); link; link = link->NextSiblingElement("link"))
    for (const char* kind : {"visual", "collision"})
      for (XMLElement* v = link->FirstChildElement(kind); v;) {
        XMLElement* next = v->NextSiblingElement(kind);
        const XMLElement* geometry = v->FirstChildElement("geometry");
        const XMLElement* mesh = geometry ? geometry->FirstChildElement("mesh") : nullptr;
        if (mesh) {
          // MuJoCo strips a URDF mesh's path and looks for the file name in the URDF's folder.
          const fs::path file = dir / fs::path(attr(mesh, "filename")).filename();
          if (!loadable_mesh(file)) {
            warnings.push_back(fmt::format("link '{}': {} dropped: mesh '{}' has no loadable file ({})", attr(link, "name"),
                                           kind, attr(mesh, "filename"), file.string()));
            link->DeleteChild(v);
          }
        }
        v = next;
      }
  XMLElement* mujoco = robot->FirstChildElement("mujoco");
  if (!mujoco) mujoco = robot->InsertNewChildElement("mujoco");
  XMLElement* compiler = mujoco->FirstChildElement("compiler");
  if (!compiler) compiler = mujoco->InsertNewChildElement("compiler");
  compiler->SetAttribute("fusestatic", "false");  // keep the tool frame's link as a body
  compiler->SetAttribute("discardvisual", "false");
  return limits;
}

// Elements of the saved MJCF in MuJoCo's id order (mj_saveLastXML writes a body's own elements
// before its children, so document order is id order).
struct Elements {
  std::vector<XMLElement*> bodies, joints, geoms, sites;
};

void index_body(XMLElement* body, Elements& e) {
  e.bodies.push_back(body);
  for (XMLElement* c = body->FirstChildElement(); c; c = c->NextSiblingElement()) {
    const std::string tag = c->Name();
    if (tag == "joint" || tag == "freejoint") e.joints.push_back(c);
    else if (tag == "geom") e.geoms.push_back(c);
    else if (tag == "site") e.sites.push_back(c);
  }
  for (XMLElement* c = body->FirstChildElement("body"); c; c = c->NextSiblingElement("body")) index_body(c, e);
}

XMLElement* child(XMLElement* parent, const char* tag, bool first = false) {
  XMLElement* e = parent->FirstChildElement(tag);
  if (e) return e;
  e = parent->GetDocument()->NewElement(tag);
  return first ? parent->InsertFirstChild(e)->ToElement() : parent->InsertEndChild(e)->ToElement();
}

std::string vec_text(const double* v, int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s += fmt::format("{}{}", i ? " " : "", v[i]);
  return s;
}

// A motor table in TOML: one table per joint, [JOINT] with Ra, KE, KT, Bm, Jm and gear.
std::map<std::string, MotorParams> read_motor_table_toml(const std::string& path) {
  const toml::table doc = parse_toml_file(path);
  const TableReader root(&doc, path, "");
  std::map<std::string, MotorParams> out;
  for (const std::string& joint : root.keys()) {
    const TableReader t = root.table(joint);
    MotorParams p;
    p.Ra = t.number("Ra", Range::positive(1e4));
    p.KE = t.number("KE", Range::nonnegative(100));
    p.KT = t.number("KT", Range::positive(100));
    p.Bm = t.number("Bm", Range::nonnegative(100));
    p.Jm = t.number("Jm", Range::nonnegative(10));
    p.gear = t.number("gear", Range::positive(1e5));
    t.reject_unknown_keys();
    out.emplace(joint, p);
  }
  return out;
}

// A motor table: CSV with the header joint,Ra,KE,KT,Bm,Jm,gear, one row per joint; or TOML (.toml).
std::map<std::string, MotorParams> read_motor_table(const std::string& path) {
  if (fs::path(path).extension() == ".toml") return read_motor_table_toml(path);
  const std::string text = read_whole_file(path);
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::vector<std::string> header = {"joint", "Ra", "KE", "KT", "Bm", "Jm", "gear"};
  if (csv_fields(line) != header)
    throw InputError(fmt::format("{}: line 1: the header must be {}", path, join_names(header)));
  std::map<std::string, MotorParams> out;
  for (int number = 2; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> f = csv_fields(line);
    if (f.size() != header.size()) throw InputError(fmt::format("{}: line {}: {} fields, need 7", path, number, f.size()));
    double v[6];
    for (int k = 0; k < 6; ++k) {
      char* end = nullptr;
      v[k] = std::strtod(f[k + 1].c_str(), &end);
      if (f[k + 1].empty() || *end || !std::isfinite(v[k]) || v[k] < 0)
        throw InputError(fmt::format("{}: line {}: {} must be a number >= 0 (got '{}')", path, number, header[k + 1], f[k + 1]));
    }
    MotorParams p;
    p.Ra = v[0], p.KE = v[1], p.KT = v[2], p.Bm = v[3], p.Jm = v[4], p.gear = v[5];
    if (!(p.Ra > 0 && p.KT > 0 && p.gear > 0))
      throw InputError(fmt::format("{}: line {}: Ra, KT and gear must be > 0", path, number));
    if (!out.emplace(f[0], p).second) throw InputError(fmt::format("{}: line {}: joint '{}' given twice", path, number, f[0]));
  }
  return out;
}

// Where the torque limit of joint j comes from: URDF effort, the replaced actuator's forcerange,
// its kp x ctrlrange (a position servo) or gain x ctrlrange (a motor); 0 when none.
double torque_limit(const mjModel* m, int j, const UrdfLimits& urdf, std::string& source) {
  const char* name = mj_id2name(m, mjOBJ_JOINT, j);
  if (name && urdf.effort.count(name)) return source = "URDF effort", urdf.effort.at(name);
  for (int a = 0; a < m->nu; ++a) {
    if (m->actuator_trntype[a] != mjTRN_JOINT || m->actuator_trnid[2 * a] != j) continue;
    const double gear = std::abs(m->actuator_gear[6 * a]);
    const double* fr = m->actuator_forcerange + 2 * a;
    const double* cr = m->actuator_ctrlrange + 2 * a;
    if (m->actuator_forcelimited[a]) return source = "forcerange", gear * std::max(std::abs(fr[0]), std::abs(fr[1]));
    if (m->actuator_ctrllimited[a] && m->actuator_gaintype[a] == mjGAIN_FIXED) {
      const double kp = std::abs(m->actuator_gainprm[mjNGAIN * a]);
      const bool servo = m->actuator_biastype[a] == mjBIAS_AFFINE && m->actuator_biasprm[mjNBIAS * a + 1] < 0;
      source = servo ? "kp x ctrlrange" : "gain x ctrlrange";
      return gear * kp * std::max(std::abs(cr[0]), std::abs(cr[1]));
    }
  }
  return 0;
}

// The body ee and payload go on by default: the last joint's body, followed down while it has
// exactly one child (a tool link, a flange).
int default_hand_body(const mjModel* m) {
  int b = m->jnt_bodyid[m->njnt - 1];
  for (;;) {
    int only = -1, count = 0;
    for (int c = b + 1; c < m->nbody; ++c)
      if (m->body_parentid[c] == b) only = c, ++count;
    if (count != 1) return b;
    b = only;
  }
}

bool below(const mjModel* m, int body, int ancestor) {
  while (body > 0 && body != ancestor) body = m->body_parentid[body];
  return body == ancestor;
}


// Rest postures to try for the scene template, deterministic: the model's reference posture,
// then postures spread inside the central part of the joint ranges.
std::vector<Eigen::VectorXd> rest_candidates(const mjModel* m, int count) {
  const int n = m->njnt;
  std::vector<Eigen::VectorXd> out;
  auto clamp_in = [&](Eigen::VectorXd q) {
    for (int j = 0; j < n; ++j)
      if (m->jnt_limited[j]) {
        const double lo = m->jnt_range[2 * j], hi = m->jnt_range[2 * j + 1], margin = 0.15 * (hi - lo);
        q[j] = std::clamp(q[j], lo + margin, hi - margin);
      }
    return q;
  };
  Eigen::VectorXd q0(n);
  for (int j = 0; j < n; ++j) q0[j] = m->qpos0[m->jnt_qposadr[j]];
  out.push_back(clamp_in(q0));
  std::mt19937 rng(27);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 1; k < count; ++k) {
    Eigen::VectorXd q = q0;
    for (int j = 0; j < n; ++j) q[j] += (m->jnt_limited[j] ? 0.35 * (m->jnt_range[2 * j + 1] - m->jnt_range[2 * j]) : 1.0) * u(rng);
    out.push_back(clamp_in(q));
  }
  return out;
}

std::string degrees_list(const Eigen::VectorXd& q) {
  std::vector<std::string> s;
  for (Eigen::Index i = 0; i < q.size(); ++i) s.push_back(fmt::format("{}", to_degrees(q[i])));
  std::string out;
  for (const std::string& x : s) out += (out.empty() ? "" : ", ") + x;
  return "[" + out + "]";
}

std::string point_text(const Eigen::Vector3d& p) { return fmt::format("[{}, {}, {}]", p.x(), p.y(), p.z()); }

struct TemplatePath {
  Eigen::Vector3d center, normal, start_direction;
  double radius = 0, speed = 0;
};

std::string scene_text(const std::string& name, const std::string& model, const ArmImportResult& r, const TemplatePath& p,
                       double pid_kp, double pid_kd) {
  const double lap = 2 * M_PI * p.radius / p.speed;
  return fmt::format(
      R"(# Written by `armsim arm import` for {model}: a circle of {r_cm:.1f} cm around the hand's rest
# position, in the vertical plane facing away from the base, one lap in {lap:.0f} s; the start pose is
# the inverse kinematics of the path's start from the rest posture. Next: armsim train {name}.toml
# (the NMPC's networks, at [training]'s sample time), then armsim league {name}.toml.
name = "{name}"
description = "{name} (imported): circle of radius {r_cm:.1f} cm at {speed_cm:.2f} cm/s"
model = "{model}"
duration_s = {duration:.1f}
initial_q_deg = {q0}
rest_q_deg = {rest}

[path]
kind = "circle"
center = {center}
normal = {normal}
start_direction = {dir}
radius_m = {radius}
speed_mps = {speed}

[metrics]
reach_tolerance_m = 0.002
reach_hold_s = 1.0
settle_time_s = 2.0

# Computed torque: joint-space PD in acceleration units, the same for any arm (natural frequency
# sqrt(kp) = 10 rad/s, critically damped), at the 1 ms physics step.
[controllers.ctc]
kp = 100.0
kv = 20.0
sample_time_s = 0.001

# PID in volts per radian, scaled to the motors' back-EMF voltage per joint speed n KE (docs/own-arm.md).
[controllers.pid]
kp = {pid_kp:.1f}
ki = {pid_ki:.1f}
kd = {pid_kd:.2f}
sample_time_s = 0.001

# The NMPC predicts over one of its samples: training must use the same sample time.
[controllers.nmpc]
sample_time_s = 0.05

[training]
sample_time_s = 0.05
weights = "{name}.neural.json"
)",
      fmt::arg("model", model), fmt::arg("name", name), fmt::arg("r_cm", 100 * p.radius), fmt::arg("lap", lap),
      fmt::arg("speed_cm", 100 * p.speed), fmt::arg("duration", std::ceil(lap) + 2.0), fmt::arg("q0", degrees_list(r.start_q)),
      fmt::arg("rest", degrees_list(r.rest_q)), fmt::arg("center", point_text(p.center)), fmt::arg("normal", point_text(p.normal)),
      fmt::arg("dir", point_text(p.start_direction)), fmt::arg("radius", p.radius), fmt::arg("speed", p.speed),
      fmt::arg("pid_kp", pid_kp), fmt::arg("pid_ki", 2 * pid_kp), fmt::arg("pid_kd", pid_kd));
}

}  // namespace

ArmImportResult import_arm(const ArmImportOptions& o) {
  install_motor_callbacks();
  const std::string& input = o.input;
  check_path_text(input, "arm file");
  if (!fs::is_regular_file(input)) throw InputError(input + ": no such arm file");
  check_path_option(o.out, "--out");
  if (fs::path(o.out).extension() != ".xml")
    throw InputError("--out: " + o.out + " must end in .xml (the scene template goes beside it, as .toml)");
  if (!(o.bus_voltage > 0 && o.bus_voltage <= 1000)) throw InputError("--bus-voltage: must be in (0, 1000] V");
  if (!(o.default_speed_limit > 0 && o.default_speed_limit <= 100)) throw InputError("--speed-limit: must be in (0, 100] rad/s");
  ArmImportResult r;
  r.bus_voltage = o.bus_voltage;
  const fs::path in_dir = fs::absolute(input).parent_path();

  // 1. The input, with what MuJoCo cannot load taken out, compiled.
  XMLDocument source;
  parse_xml(source, input, read_whole_file(input));
  const bool urdf = std::strcmp(source.RootElement()->Name(), "robot") == 0;
  UrdfLimits urdf_limits;
  if (urdf) urdf_limits = prepare_urdf(source, in_dir, r.warnings);
  else drop_missing_meshes_mjcf(source, in_dir, r.warnings);
  std::string error;
  ModelPtr m = compile_xml(fs::absolute(input).string(), to_text(source), error);
  if (!m) throw InputError(fmt::format("{}: MuJoCo cannot compile it: {}", input, error));
  if (m->njnt < 1) throw InputError(input + ": no joints (an arm needs at least one hinge joint)");
  for (int j = 0; j < m->njnt; ++j)
    if (m->jnt_type[j] != mjJNT_HINGE)
      throw InputError(fmt::format("{}: joint {} is not a hinge (armsim drives hinge joints in one chain)", input,
                                   label(m.get(), mjOBJ_JOINT, j)));

  // 2. MuJoCo's own MJCF of it (a URDF becomes MJCF), indexed in id order.
  const fs::path saved = fs::temp_directory_path() / fmt::format("armsim-import-{}.xml", getpid());
  char save_error[1024] = "";
  const bool saved_ok = mj_saveLastXML(saved.c_str(), m.get(), save_error, sizeof(save_error));
  std::string saved_text;
  if (saved_ok) saved_text = read_whole_file(saved.string());
  std::error_code ignored;
  fs::remove(saved, ignored);
  if (!saved_ok) throw InputError(fmt::format("{}: MuJoCo cannot write it back as MJCF: {}", input, save_error));
  XMLDocument doc;
  parse_xml(doc, input, saved_text);
  XMLElement* root = doc.RootElement();
  Elements el;
  index_body(child(root, "worldbody"), el);
  if (static_cast<int>(el.bodies.size()) != m->nbody || static_cast<int>(el.joints.size()) != m->njnt ||
      static_cast<int>(el.geoms.size()) != m->ngeom || static_cast<int>(el.sites.size()) != m->nsite)
    throw InputError(input + ": unsupported structure (MuJoCo's written MJCF does not list its bodies in order)");

  // 3. Where ee and payload go.
  const int last_joint_body = m->jnt_bodyid[m->njnt - 1];
  int hand_body = -1;
  double hand_pos[3] = {0, 0, 0}, hand_quat[4] = {1, 0, 0, 0};
  const int existing_ee = mj_name2id(m.get(), mjOBJ_SITE, "ee");
  const std::string target = !o.ee.empty() ? o.ee : existing_ee >= 0 ? "ee" : "";
  if (!target.empty()) {
    if (const int s = mj_name2id(m.get(), mjOBJ_SITE, target.c_str()); s >= 0) {
      hand_body = m->site_bodyid[s];
      std::copy_n(m->site_pos + 3 * s, 3, hand_pos);
      std::copy_n(m->site_quat + 4 * s, 4, hand_quat);
    } else if (const int b = mj_name2id(m.get(), mjOBJ_BODY, target.c_str()); b >= 0) {
      hand_body = b;
    } else {
      throw InputError(fmt::format("--ee '{}': {} has no body or site of that name", target, input));
    }
    if (!below(m.get(), hand_body, last_joint_body))
      throw InputError(fmt::format("--ee '{}': must be on the last joint {}'s body or below it (in {})", target,
                                   label(m.get(), mjOBJ_JOINT, m->njnt - 1), input));
  } else {
    hand_body = default_hand_body(m.get());
  }
  if (mj_name2id(m.get(), mjOBJ_BODY, "payload") >= 0)
    throw InputError(input + ": already has a body 'payload' (armsim adds its own at the hand; rename it)");

  // 4. Motors: from the table, else sized from each joint's limits.
  std::map<std::string, MotorParams> table;
  if (!o.motors_file.empty()) {
    check_path_text(o.motors_file, "--motors");
    if (!fs::is_regular_file(o.motors_file)) throw InputError(o.motors_file + ": no such motor table (--motors)");
    table = read_motor_table(o.motors_file);
  }
  DataPtr d = make_data(m.get());
  mj_forward(m.get(), d.get());  // qfrc_bias at qpos0: gravity, for joints with no stated limit
  for (int j = 0; j < m->njnt; ++j) {
    ImportedMotor im;
    const char* name = mj_id2name(m.get(), mjOBJ_JOINT, j);
    im.joint = name && *name ? name : fmt::format("joint{}", j + 1);
    if (!o.motors_file.empty()) {
      auto it = table.find(im.joint);
      if (it == table.end()) throw InputError(fmt::format("{}: no row for joint '{}' (--motors)", o.motors_file, im.joint));
      im.motor = it->second;
      im.torque_source = im.speed_source = "table";
    } else {
      im.torque_limit = torque_limit(m.get(), j, urdf_limits, im.torque_source);
      if (!(im.torque_limit > 0)) {
        // No limit stated: three times the gravity torque at the reference posture, at least 1 N m.
        im.torque_limit = std::max(1.0, 3 * std::abs(d->qfrc_bias[m->jnt_dofadr[j]]));
        im.torque_source = "3 x gravity";
        r.warnings.push_back(fmt::format("joint '{}': no torque limit in {}: sized for {:.3g} N m (3 x its gravity torque at "
                                         "the reference posture, at least 1 N m); give --motors to choose", im.joint, input, im.torque_limit));
      }
      if (urdf_limits.velocity.count(im.joint)) {
        im.speed_limit = urdf_limits.velocity.at(im.joint);
        im.speed_source = "URDF velocity";
      } else {
        im.speed_limit = o.default_speed_limit;
        im.speed_source = "default";
      }
      im.motor = size_motor(im.torque_limit, im.speed_limit, o.bus_voltage);
    }
    r.motors.push_back(im);
  }
  if (!o.motors_file.empty())
    for (const auto& entry : table) {
      const std::string& joint = entry.first;  // a named variable: a lambda cannot capture a structured binding in C++17
      if (std::none_of(r.motors.begin(), r.motors.end(), [&](const ImportedMotor& im) { return im.joint == joint; }))
        throw InputError(fmt::format("{}: joint '{}' is not a joint of {} (--motors)", o.motors_file, joint, input));
    }

  // 5. The edits. Actuators (and their defaults, which would set the new motors' terms) go.
  for (int a = 0; a < m->nu; ++a)
    if (m->actuator_forcelimited[a])
      r.warnings.push_back(fmt::format("actuator {}: forcerange [{}, {}] removed (a servo's torque clip; the motor's voltage "
                                       "limit bounds its torque)", label(m.get(), mjOBJ_ACTUATOR, a),
                                       m->actuator_forcerange[2 * a], m->actuator_forcerange[2 * a + 1]));
  for (XMLElement* a = root->FirstChildElement("actuator"); a;) {
    XMLElement* next = a->NextSiblingElement("actuator");
    root->DeleteChild(a);
    a = next;
  }
  std::vector<XMLElement*> doomed;
  for_each_element(root, [&](XMLElement* e) {
    const std::string tag = e->Name();
    XMLElement* parent = e->Parent()->ToElement();
    static const std::set<std::string> actuator_tags = {"general",  "motor",  "position",    "velocity", "cylinder",
                                                        "muscle",   "adhesion", "intvelocity", "damper"};
    if (parent && std::strcmp(parent->Name(), "default") == 0 && actuator_tags.count(tag))
      doomed.push_back(e);  // actuator defaults would set the new motors' terms
    if (parent && std::strcmp(parent->Name(), "sensor") == 0 && tag.rfind("actuator", 0) == 0) {
      r.warnings.push_back(fmt::format("sensor <{}> {}removed: its actuator is replaced", tag,
                                       e->Attribute("name") ? "'" + attr(e, "name") + "' " : ""));
      doomed.push_back(e);
    }
    if (tag == "key") e->DeleteAttribute("ctrl"), e->DeleteAttribute("act");
  });
  for (XMLElement* e : doomed) e->Parent()->DeleteChild(e);

  XMLElement* actuator = root->InsertNewChildElement("actuator");
  for (int j = 0; j < m->njnt; ++j) {
    const MotorParams& p = r.motors[j].motor;
    XMLElement* joint = el.joints[j];
    if (!joint->Attribute("name")) joint->SetAttribute("name", r.motors[j].joint.c_str());
    XMLElement* g = actuator->InsertNewChildElement("general");
    g->SetAttribute("name", (r.motors[j].joint + "_motor").c_str());
    g->SetAttribute("joint", r.motors[j].joint.c_str());
    g->SetAttribute("gear", fmt::format("{}", p.gear).c_str());
    g->SetAttribute("ctrllimited", "true");
    g->SetAttribute("ctrlrange", fmt::format("{} {}", -o.bus_voltage, o.bus_voltage).c_str());
    g->SetAttribute("forcelimited", "false");
    g->SetAttribute("gaintype", "user");
    g->SetAttribute("biastype", "user");
    g->SetAttribute("gainprm", fmt::format("{} {} {} {} {}", p.Ra, p.KE, p.KT, p.Bm, kArmatureDcMotorKind).c_str());
    joint->SetAttribute("armature", fmt::format("{}", p.Jm * p.gear * p.gear).c_str());
    const double damping = m->dof_damping[m->jnt_dofadr[j]], back_emf = p.joint_damping();
    if (damping > kServoDampingFraction * back_emf) {
      r.warnings.push_back(fmt::format("joint '{}': damping {} N m s/rad removed: a servo's D term, {:.0f}x the motor's "
                                       "back-EMF damping {:.4g} (friction above {} of it is not kept)",
                                       r.motors[j].joint, damping, damping / back_emf, back_emf, kServoDampingFraction));
      joint->SetAttribute("damping", "0");
    } else {
      joint->SetAttribute("damping", fmt::format("{}", damping).c_str());
    }
  }

  XMLElement* option = child(root, "option", true);
  if (m->opt.timestep != 0.001)
    r.warnings.push_back(fmt::format("timestep {} s set to 0.001 s (armsim's physics step)", m->opt.timestep));
  option->SetAttribute("timestep", "0.001");
  if (!o.keep_contacts) {
    child(option, "flag")->SetAttribute("contact", "disable");
    XMLElement* size = child(root, "size");
    size->SetAttribute("njmax", 4 * m->njnt + 10);  // limits and dry friction only
    size->SetAttribute("nconmax", 10);
  }

  // Bodies left with no drawn geom show their hidden (collision) geoms in group 0.
  int shown = 0;
  for (int b = 0; b < m->nbody; ++b) {
    bool drawn = false;
    for (int g = 0; g < m->ngeom; ++g)
      if (m->geom_bodyid[g] == b && m->geom_group[g] < kDrawnGeomGroups) drawn = true;
    if (drawn) continue;
    for (int g = 0; g < m->ngeom; ++g)
      if (m->geom_bodyid[g] == b) el.geoms[g]->SetAttribute("group", 0), ++shown;
  }
  if (shown)
    r.warnings.push_back(fmt::format("{} geoms in hidden groups (3-5, collision shapes) moved to group 0 on bodies that had "
                                     "no drawn geom (armsim draws groups 0-2)", shown));

  XMLElement* hand = el.bodies[hand_body];
  if (existing_ee < 0 || (!o.ee.empty() && o.ee != "ee")) {
    if (existing_ee >= 0) el.sites[existing_ee]->SetAttribute("name", "ee_original");
    XMLElement* site = hand->InsertNewChildElement("site");
    site->SetAttribute("name", "ee");
    site->SetAttribute("pos", vec_text(hand_pos, 3).c_str());
    site->SetAttribute("size", 0.01);
    site->SetAttribute("group", 0);
    site->SetAttribute("rgba", "1 .5 .1 1");
  }
  XMLElement* payload = hand->InsertNewChildElement("body");
  payload->SetAttribute("name", "payload");
  payload->SetAttribute("pos", vec_text(hand_pos, 3).c_str());
  payload->SetAttribute("quat", vec_text(hand_quat, 4).c_str());
  XMLElement* inertial = payload->InsertNewChildElement("inertial");
  inertial->SetAttribute("pos", "0 0 0");
  inertial->SetAttribute("mass", 0);
  inertial->SetAttribute("diaginertia", "0 0 0");
  XMLElement* ball = payload->InsertNewChildElement("geom");
  ball->SetAttribute("name", "payload");
  ball->SetAttribute("type", "sphere");
  ball->SetAttribute("size", 0.03);
  ball->SetAttribute("contype", 0);
  ball->SetAttribute("conaffinity", 0);
  ball->SetAttribute("group", 0);
  ball->SetAttribute("rgba", ".85 .2 .2 0");

  // Asset folders relative to the output's folder.
  const fs::path out_dir = fs::absolute(o.out).parent_path();
  XMLElement* compiler = child(root, "compiler", true);
  bool has_files = false;
  for (XMLElement* asset = root->FirstChildElement("asset"); asset; asset = asset->NextSiblingElement("asset"))
    for (XMLElement* a = asset->FirstChildElement(); a; a = a->NextSiblingElement()) has_files = has_files || a->Attribute("file");
  for (const char* key : {"meshdir", "texturedir", "assetdir"}) {
    const std::string v = attr(compiler, key);
    if (!v.empty() && !fs::path(v).is_absolute())
      compiler->SetAttribute(key, fs::relative(in_dir / v, out_dir).string().c_str());
    else if (v.empty() && has_files && std::strcmp(key, "assetdir") != 0 && in_dir != out_dir)
      compiler->SetAttribute(key, fs::relative(in_dir, out_dir).string().c_str());
  }

  // 6. The result, compiled again and checked against the contract.
  const std::string arm_text = to_text(doc);
  ModelPtr arm = compile_xml(fs::absolute(o.out).string(), arm_text, error);
  if (!arm) throw InputError(fmt::format("{}: the converted arm does not compile ({}); please report this", input, error));
  if (const auto v = arm_contract_violations(arm.get()); !v.empty())
    throw InputError(fmt::format("{}: the converted arm breaks armsim's contract: {}", input, v.front().what));

  // 7. The scene template, checked by the scene loader on the written arm.
  IkSettings ik;
  const std::shared_ptr<const ArmKinematics> kin = make_arm_kinematics(arm.get(), ik);
  DataPtr ad = make_data(arm.get());
  mj_forward(arm.get(), ad.get());
  const Eigen::Vector3d base = Eigen::Map<const Eigen::Vector3d>(ad->xanchor);  // the first joint's anchor
  double pid_back_emf = 0;  // the largest n KE: volts per joint rad/s
  for (const ImportedMotor& im : r.motors) pid_back_emf = std::max(pid_back_emf, im.motor.gear * im.motor.KE);
  const double pid_kd = 0.7 * pid_back_emf, pid_kp = 40 * (pid_back_emf + pid_kd);

  const std::string stem = fs::path(o.out).stem().string();
  fs::path scene_path = fs::path(o.out);
  scene_path.replace_extension(".toml");
  Staged arm_out(o.out, Staged::Kind::kFile, "--out");
  Staged scene_out(scene_path.string(), Staged::Kind::kFile, "--out");
  write_whole_file(arm_out.path(), arm_text);
  std::string last_error;
  bool found = false;
  for (const Eigen::VectorXd& rest : rest_candidates(arm.get(), 40)) {
    if (!kin->regular(rest)) continue;
    const Eigen::Vector3d hand = kin->position(rest);
    Eigen::Vector3d out = hand - base;
    out.z() = 0;
    const Eigen::Vector3d normal = out.norm() > 1e-3 ? Eigen::Vector3d(out.normalized()) : Eigen::Vector3d::UnitX();
    TemplatePath p;
    p.center = hand;
    p.normal = normal;
    p.start_direction = Eigen::Vector3d::UnitZ();
    p.radius = std::clamp(0.1 * (hand - base).norm(), 0.005, 0.03);
    p.speed = 2 * M_PI * p.radius / 10.0;  // one lap in 10 s
    const Eigen::Vector3d start = p.center + p.radius * p.start_direction;
    const std::optional<Eigen::VectorXd> q0 = kin->inverse(start, rest);
    if (!q0) continue;
    r.rest_q = rest;
    r.start_q = *q0;
    r.hand_rest = hand;
    const std::string check_text = scene_text(stem, fs::path(arm_out.path()).filename().string(), r, p, pid_kp, pid_kd);
    write_whole_file(scene_out.path(), check_text);
    try {
      const Scene s = load_scene(scene_out.path());
      found = true;
      write_whole_file(scene_out.path(), scene_text(stem, fs::path(o.out).filename().string(), r, p, pid_kp, pid_kd));
      break;
    } catch (const InputError& e) {
      last_error = e.what();
    }
  }
  if (!found)
    throw InputError(fmt::format("{}: no rest posture found whose circle the scene loader accepts (last: {}); the arm "
                                 "converts but needs a scene written by hand", input, last_error));
  arm_out.commit("armsim arm import");
  scene_out.commit("armsim arm import");
  r.arm_file = o.out;
  r.scene_file = scene_path.string();
  return r;
}

std::string motor_table(const ArmImportResult& r) {
  std::string s = fmt::format("{:<16} {:>8} {:>11} {:>13} {:>14} {:>9} {:>10} {:>11}  {}\n", "joint", "gear", "stall N m",
                              "no-load rad/s", "back-EMF Nms/r", "Ra ohm", "KE=KT", "armature", "sized from");
  for (const ImportedMotor& im : r.motors) {
    const MotorParams& p = im.motor;
    const std::string from = im.torque_source == "table"
                                 ? "motor table"
                                 : fmt::format("{:.4g} N m ({}), {:.4g} rad/s ({})", im.torque_limit, im.torque_source,
                                               im.speed_limit, im.speed_source);
    s += fmt::format("{:<16} {:>8.4g} {:>11.4g} {:>13.4g} {:>14.4g} {:>9.4g} {:>10.4g} {:>11.4g}  {}\n", im.joint, p.gear,
                     p.joint_stall_torque(r.bus_voltage), p.joint_no_load_speed(r.bus_voltage), p.joint_damping(), p.Ra,
                     p.KT, p.Jm * p.gear * p.gear, from);
  }
  return s + fmt::format("bus voltage {} V\n", r.bus_voltage);
}

bool is_arm_file(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".xml" || ext == ".urdf" || ext == ".mjcf";
}

ArmCheckReport check_arm_file(const std::string& path) {
  install_motor_callbacks();
  check_path_text(path, "arm file");
  if (!fs::is_regular_file(path)) throw InputError(path + ": no such arm file");
  XMLDocument doc;
  parse_xml(doc, path, read_whole_file(path));
  ArmCheckReport r;
  r.file = path;
  // Missing meshes are reported, not fatal: the rest of the arm is still checked.
  const fs::path dir = fs::absolute(path).parent_path();
  if (std::strcmp(doc.RootElement()->Name(), "robot") == 0) prepare_urdf(doc, dir, r.warnings);
  else drop_missing_meshes_mjcf(doc, dir, r.warnings);
  std::string error;
  ModelPtr m = compile_xml(fs::absolute(path).string(), to_text(doc), error);
  if (!m) throw InputError(fmt::format("{}: MuJoCo cannot compile it: {}", path, error));
  r.violations = arm_contract_violations(m.get());
  // The scene loader's check of the motors' voltage limit (scene.cc, read_voltage_limit), on the arm alone.
  for (int a = 0; a < m->nu; ++a) {
    const double limit = m->actuator_ctrlrange[1];
    if (!m->actuator_ctrllimited[a] || !(limit > 0) || m->actuator_ctrlrange[2 * a] != -limit ||
        m->actuator_ctrlrange[2 * a + 1] != limit)
      r.violations.push_back({fmt::format("actuator {}: every motor needs ctrllimited=\"true\" and the same symmetric "
                                          "ctrlrange (\"-L L\" volts) as the first", label(m.get(), mjOBJ_ACTUATOR, a)),
                              "set ctrllimited=\"true\" ctrlrange=\"-L L\" with the bus voltage L on every motor"});
  }
  for (std::string& w : arm_warnings(m.get())) r.warnings.push_back(std::move(w));
  if (!r.violations.empty()) return r;

  const std::vector<MotorParams> motors = motor_params(m.get());
  DataPtr d = make_data(m.get());
  const int ee = mj_name2id(m.get(), mjOBJ_SITE, "ee");
  mj_forward(m.get(), d.get());
  r.hand_rest = Eigen::Map<const Eigen::Vector3d>(d->site_xpos + 3 * ee);
  const Eigen::Vector3d base = Eigen::Map<const Eigen::Vector3d>(d->xanchor);
  // Holding at the reference posture with kCheckPayloadKg at the hand: mj_inverse at rest.
  ModelPtr loaded = copy_model(m.get());
  set_payload_mass(loaded.get(), kCheckPayloadKg);
  DataPtr dl = make_data(loaded.get());
  mj_setConst(loaded.get(), dl.get());
  mj_inverse(loaded.get(), dl.get());
  r.gravity_torque.resize(m->njnt);
  r.stall_torque.resize(m->njnt);
  for (int j = 0; j < m->njnt; ++j) {
    r.joints.push_back(label(m.get(), mjOBJ_JOINT, j));
    r.gravity_torque[j] = dl->qfrc_inverse[m->jnt_dofadr[j]];
    const double v = std::max(std::abs(m->actuator_ctrlrange[2 * j]), std::abs(m->actuator_ctrlrange[2 * j + 1]));
    r.stall_torque[j] = motors[j].joint_stall_torque(m->actuator_ctrllimited[j] ? v : 0);
  }
  // Reach: the hand's distance from the first joint's anchor over random postures within the stops.
  std::mt19937 rng(1);
  r.reach_samples = 2000;
  r.reach_min = INFINITY;
  for (int k = 0; k < r.reach_samples; ++k) {
    for (int j = 0; j < m->njnt; ++j) {
      const bool lim = m->jnt_limited[j];
      std::uniform_real_distribution<double> u(lim ? m->jnt_range[2 * j] : -M_PI, lim ? m->jnt_range[2 * j + 1] : M_PI);
      d->qpos[m->jnt_qposadr[j]] = u(rng);
    }
    mj_kinematics(m.get(), d.get());
    const double dist = (Eigen::Map<const Eigen::Vector3d>(d->site_xpos + 3 * ee) - base).norm();
    r.reach_min = std::min(r.reach_min, dist);
    r.reach_max = std::max(r.reach_max, dist);
  }
  return r;
}

std::string format_arm_check(const ArmCheckReport& r) {
  std::string s = fmt::format("{}: arm alone (armsim's contract, models/README.md)\n", r.file);
  for (const ArmViolation& v : r.violations) s += fmt::format("  VIOLATION: {}\n    fix: {}\n", v.what, v.fix);
  for (const std::string& w : r.warnings) s += fmt::format("  warning: {}\n", w);
  if (!r.violations.empty()) return s + fmt::format("  {} violations, {} warnings\n", r.violations.size(), r.warnings.size());
  s += fmt::format("  hand (site 'ee') at the reference posture: ({:.4f}, {:.4f}, {:.4f}) m\n", r.hand_rest.x(), r.hand_rest.y(),
                   r.hand_rest.z());
  s += fmt::format("  reach: the hand {:.4f} to {:.4f} m from the first joint's anchor ({} random postures within the stops)\n",
                   r.reach_min, r.reach_max, r.reach_samples);
  s += fmt::format("  holding at the reference posture with {} kg at the hand (mj_inverse at rest vs. stall torque at the "
                   "voltage limit):\n", kCheckPayloadKg);
  for (size_t j = 0; j < r.joints.size(); ++j) {
    const double g = std::abs(r.gravity_torque[j]);
    s += fmt::format("    joint {:<16} gravity {:>9.3f} N m, stall {:>9.3f} N m, margin {}\n", r.joints[j], g, r.stall_torque[j],
                     g > 1e-9 ? fmt::format("{:.1f}x", r.stall_torque[j] / g) : "-");
  }
  return s + fmt::format("  0 violations, {} warnings\n", r.warnings.size());
}

}  // namespace armsim
