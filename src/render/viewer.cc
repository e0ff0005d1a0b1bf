#include <armsim/render/viewer.h>

#include <GLFW/glfw3.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <thread>

#include <armsim/controllers/controller.h>
#include <armsim/core/interrupt.h>
#include <armsim/render/decor.h>
#include <armsim/core/errors.h>
#include <armsim/arm/model.h>
#include <armsim/arm/plant.h>
#include <armsim/render/render_context.h>
#include <armsim/sim/simulation.h>
#include <armsim/core/text.h>

namespace armsim {
namespace {

using Clock = std::chrono::steady_clock;

const std::map<std::string, int>& key_codes() {
  static const std::map<std::string, int> codes = {
      {"space", GLFW_KEY_SPACE}, {"right", GLFW_KEY_RIGHT}, {"backspace", GLFW_KEY_BACKSPACE},
      {"plus", GLFW_KEY_KP_ADD}, {"minus", GLFW_KEY_KP_SUBTRACT}, {"tab", GLFW_KEY_TAB},
      {"p", GLFW_KEY_P},         {"h", GLFW_KEY_H},         {"escape", GLFW_KEY_ESCAPE}};
  return codes;
}

// One controller on the scene's plant: SceneStepper (the rules of run_scene) plus what the window
// needs, since here the user may pause, step or change the payload at any time.
class LiveRun {
 public:
  LiveRun(const Scene& scene, const std::string& controller) : scene_(scene), stepper_(scene, controller) {}
  void step() { stepper_.step(); }
  double time() const { return stepper_.time(); }
  double sample_time() const { return stepper_.controller().sample_time(); }
  const std::string& name() const { return stepper_.name(); }
  const Plant& plant() const { return stepper_.plant(); }
  Eigen::Vector3d reference() const { return scene_.path->sample(time()).position; }
  void set_payload(double kg) { stepper_.plant().set_payload_mass(kg); }

 private:
  const Scene& scene_;
  SceneStepper stepper_;
};

// Window state reached from GLFW's callbacks through the window's user pointer.
struct Input {
  std::deque<int> keys;
  bool left = false, right = false, shift = false;
  double x = 0, y = 0, scroll = 0;
  double dx = 0, dy = 0;  // mouse motion since the last frame, while a button is held
};

struct GlfwSession {
  GlfwSession() {
    glfwSetErrorCallback([](int code, const char* text) { fmt::print(stderr, "GLFW error {}: {}\n", code, text); });
    if (!glfwInit()) throw std::runtime_error("cannot initialise GLFW (no X display? run under xvfb-run)");
  }
  ~GlfwSession() { glfwTerminate(); }
};

double payload_to_add(const Scene& scene) {
  double kg = 0;
  for (const SceneEvent& e : scene.events)
    if (e.sets_payload) kg = std::max(kg, e.payload_kg);
  return kg > 0 ? kg : 8.0;  // the paper's payload when the scene has none
}

}  // namespace

const std::vector<std::string>& viewer_key_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& [name, code] : key_codes()) n.push_back(name);
    return n;
  }();
  return names;
}

namespace {

// ---- step 1: options, checked before anything opens

// The scripted keys as GLFW key codes; InputError for a bad option.
std::deque<int> checked_options(const ViewerOptions& o) {
  find_controller(o.controller);
  if (o.width < 64 || o.height < 64 || o.width > 16384 || o.height > 16384)
    throw InputError("--width, --height: between 64 and 16384 pixels");
  if (!(o.speed > 0) || !std::isfinite(o.speed)) throw InputError("--speed: must be a positive finite number");
  if (o.max_frames < 0) throw InputError("--frames: must be >= 0");
  std::deque<int> scripted;
  for (const std::string& k : o.keys) {
    auto it = key_codes().find(k);
    if (it == key_codes().end()) {
      throw InputError(fmt::format("--keys: unknown key '{}' (known: {})", k, join_names(viewer_key_names())));
    }
    scripted.push_back(it->second);
  }
  return scripted;
}

// ---- step 2: the window, its GL context and the input callbacks

class Window {
 public:
  Window(const Scene& scene, const ViewerOptions& o) {
    glfwWindowHint(GLFW_SAMPLES, 4);
    window_ = glfwCreateWindow(o.width, o.height, ("armsim: " + scene.name).c_str(), nullptr, nullptr);
    if (!window_) throw std::runtime_error("cannot open a window (no X display or no OpenGL? run under xvfb-run)");
    glfwMakeContextCurrent(window_);
    glfwSwapInterval(1);
    glfwSetWindowUserPointer(window_, &input_);
    glfwSetKeyCallback(window_, [](GLFWwindow* w, int key, int, int action, int mods) {
      auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
      in->shift = mods & GLFW_MOD_SHIFT;
      if (action == GLFW_RELEASE) return;
      // '+' is shift+'=' on most layouts.
      if (key == GLFW_KEY_EQUAL && (mods & GLFW_MOD_SHIFT)) key = GLFW_KEY_KP_ADD;
      if (key == GLFW_KEY_MINUS) key = GLFW_KEY_KP_SUBTRACT;
      in->keys.push_back(key);
    });
    glfwSetMouseButtonCallback(window_, [](GLFWwindow* w, int button, int action, int mods) {
      auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
      const bool down = action == GLFW_PRESS;
      if (button == GLFW_MOUSE_BUTTON_LEFT) in->left = down;
      if (button == GLFW_MOUSE_BUTTON_RIGHT) in->right = down;
      in->shift = mods & GLFW_MOD_SHIFT;
      glfwGetCursorPos(w, &in->x, &in->y);
    });
    glfwSetCursorPosCallback(window_, [](GLFWwindow* w, double x, double y) {
      auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
      if (in->left || in->right) in->dx += x - in->x, in->dy += y - in->y;
      in->x = x, in->y = y;
    });
    glfwSetScrollCallback(window_, [](GLFWwindow* w, double, double dy) {
      static_cast<Input*>(glfwGetWindowUserPointer(w))->scroll += dy;
    });
  }
  ~Window() { glfwDestroyWindow(window_); }
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  GLFWwindow* get() const { return window_; }
  Input& input() { return input_; }
  bool should_close() const { return glfwWindowShouldClose(window_); }
  void close() { glfwSetWindowShouldClose(window_, 1); }

 private:
  GLFWwindow* window_ = nullptr;
  Input input_;  // the callbacks' user pointer: never moves
};

// ---- step 3: the live run and what the keys change in it

class Session {
 public:
  Session(const Scene& scene, const ViewerOptions& o) : scene_(scene), speed_(o.speed), payload_kg_(payload_to_add(scene)) {
    // Tab cycles through every controller that runs on this scene: each reads its table and
    // weights now, before the window opens. One that cannot (e.g. nmpc's network trained for
    // another arm) is left out of the cycle, unless it is the one asked for.
    for (const ControllerEntry& e : controller_registry()) {
      try {
        SceneStepper built(scene, e.name);
        controllers_.push_back(e.name);
      } catch (const InputError& error) {
        if (e.name == o.controller) throw;
        fmt::print(stderr, "view: tab skips {} on {}: {}\n", e.name, scene.name, error.what());
      }
    }
    current_ = std::find(controllers_.begin(), controllers_.end(), o.controller) - controllers_.begin();
  }

  // The plant for the first frame (after the window opened).
  void start() { restart(); }

  // One key press.
  void handle_key(int key, Window& window) {
    if (key == GLFW_KEY_ESCAPE) window.close();
    if (key == GLFW_KEY_SPACE) paused_ = !paused_;
    if (key == GLFW_KEY_H) help_ = !help_;
    if (key == GLFW_KEY_KP_ADD) speed_ = std::min(16.0, speed_ * 2);
    if (key == GLFW_KEY_KP_SUBTRACT) speed_ = std::max(1.0 / 16, speed_ / 2);
    if (key == GLFW_KEY_P) run_->set_payload(run_->plant().payload_mass() > 0 ? 0.0 : payload_kg_);
    if (key == GLFW_KEY_RIGHT && paused_)
      step_to(run_->time() + std::max(run_->sample_time(), 0.01), Clock::now() + std::chrono::seconds(5));
    if (key == GLFW_KEY_BACKSPACE || key == GLFW_KEY_TAB) {
      if (key == GLFW_KEY_TAB) current_ = (current_ + 1) % controllers_.size();
      restart();
    }
  }

  // Real-time stepping: `wall_dt` seconds of wall clock at the current speed, unless paused.
  void advance(double wall_dt, Clock::time_point now) {
    if (!paused_) step_to(run_->time() + wall_dt * speed_, now + std::chrono::milliseconds(30));
  }

  const LiveRun& run() const { return *run_; }
  const Trace& trace() const { return trace_; }
  bool paused() const { return paused_; }
  bool help() const { return help_; }
  double speed() const { return speed_; }

 private:
  void restart() {
    run_ = std::make_unique<LiveRun>(scene_, controllers_[current_]);
    trace_.clear();
  }
  void step_to(double target, Clock::time_point deadline) {
    // Stop at the deadline if the controller is slower than real time: the picture keeps moving.
    while (run_->time() < target - 1e-9 && Clock::now() < deadline) {
      run_->step();
      trace_.add(run_->plant().ee_position());
    }
  }

  const Scene& scene_;
  std::vector<std::string> controllers_;
  size_t current_ = 0;
  std::unique_ptr<LiveRun> run_;
  Trace trace_;
  bool paused_ = false, help_ = true;
  double speed_;
  const double payload_kg_;
};

// Events of one frame: GLFW's, one scripted key, then every key press in order.
void handle_events(Window& window, std::deque<int>& scripted, Session& session) {
  glfwPollEvents();
  Input& input = window.input();
  if (!scripted.empty()) input.keys.push_back(scripted.front()), scripted.pop_front();
  while (!input.keys.empty()) {
    const int key = input.keys.front();
    input.keys.pop_front();
    session.handle_key(key, window);
  }
}

// ---- step 4: drawing (the arm as the videos draw it: draw_arms in decor.h, plus text)

class Drawing {
 public:
  // Needs the window's GL context current. Drawing reads a copy of the plant's state into its own
  // model and data, as the videos do.
  Drawing(const Scene& scene, const ViewerOptions& o)
      : model_(copy_model(scene.plant_model.get())), data_(make_data(model_.get())), path_(path_geoms(*scene.path)) {
    lower_floor_below_reach(model_.get());  // drawing only: the plant simulates on its own model
    mjv_defaultOption(&vopt_);
    mjv_defaultCamera(&cam_);
    frame_path(*scene.path, cam_);
    mjv_defaultScene(&scn_);
    mjv_makeScene(model_.get(), &scn_, arm_scene_size(model_.get(), 1, static_cast<int>(path_.size())));
    // Software GL (no GPU, or Xvfb) draws shadows and reflections at a fraction of the speed.
    using GetString = const unsigned char* (*)(unsigned int);
    auto get_string = reinterpret_cast<GetString>(glfwGetProcAddress("glGetString"));
    const unsigned char* renderer = get_string ? get_string(GL_RENDERER) : nullptr;
    const std::string gl_renderer = renderer ? reinterpret_cast<const char*>(renderer) : "";
    if (gl_renderer.find("llvmpipe") != std::string::npos || gl_renderer.find("softpipe") != std::string::npos)
      scn_.flags[mjRND_SHADOW] = scn_.flags[mjRND_REFLECTION] = 0;
    mjr_defaultContext(&con_);
    mjr_makeContext(model_.get(), &con_, o.height >= 900 ? mjFONTSCALE_150 : mjFONTSCALE_100);
  }
  ~Drawing() {
    mjv_freeScene(&scn_);
    mjr_freeContext(&con_);
  }
  Drawing(const Drawing&) = delete;
  Drawing& operator=(const Drawing&) = delete;

  // Mouse motion and scroll since the last frame move the camera (then are used up).
  void move_camera(Input& input, int height) {
    if (height > 0) {
      const double h = height;
      if (input.dx != 0 || input.dy != 0) {
        const int action = input.right ? (input.shift ? mjMOUSE_MOVE_H : mjMOUSE_MOVE_V)
                                       : (input.shift ? mjMOUSE_ROTATE_H : mjMOUSE_ROTATE_V);
        mjv_moveCamera(model_.get(), action, input.dx / h, input.dy / h, &scn_, &cam_);
      }
      if (input.scroll != 0) mjv_moveCamera(model_.get(), mjMOUSE_ZOOM, 0, -0.05 * input.scroll, &scn_, &cam_);
    }
    input.dx = input.dy = input.scroll = 0;
  }

  // The arm, path, trace and reference, then the text.
  void draw(const Session& session, const mjrRect& viewport) {
    const LiveRun& run = session.run();
    const Plant& plant = run.plant();
    const Eigen::VectorXd q = plant.q();
    const Eigen::Vector3d ee = plant.ee_position(), ref = run.reference();
    draw_arms(model_.get(), data_.get(), vopt_, cam_, {ArmPose{&q, plant.payload_mass(), &session.trace(), ee}}, path_,
              ref, scn_);
    mjr_setBuffer(mjFB_WINDOW, &con_);
    mjr_render(viewport, &scn_, &con_);

    int volt_lines = 1;
    const std::string volts = format_voltages(plant.voltages(), volt_lines);
    mjr_overlay(mjFONT_BIG, mjGRID_TOPLEFT, viewport, run.name().c_str(), nullptr, &con_);
    const std::string titles = "time\nerror\nvoltages" + std::string(volt_lines - 1, '\n') + "\npayload\nspeed";
    const std::string values =
        fmt::format("{:.2f} s\n{:.3f} mm\n{}\n{:.1f} kg\nx{:g}{}", run.time(), 1000 * (ee - ref).norm(), volts,
                    plant.payload_mass(), session.speed(), session.paused() ? "  (paused)" : "");
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPRIGHT, viewport, titles.c_str(), values.c_str(), &con_);
    if (session.help())
      mjr_overlay(mjFONT_NORMAL, mjGRID_BOTTOMLEFT, viewport, "space\nright\nbackspace\n+ / -\ntab\np\nmouse\nh",
                  "pause\nstep (paused)\nreset\nspeed\nnext controller\npayload on/off\n"
                  "rotate, move (right), zoom (scroll)\nhide this help",
                  &con_);
  }

 private:
  ModelPtr model_;
  DataPtr data_;
  const std::vector<mjvGeom> path_;
  mjvOption vopt_;
  mjvCamera cam_;
  mjvScene scn_;
  mjrContext con_;
};

}  // namespace

void run_viewer(const Scene& scene, const ViewerOptions& o) {
  std::deque<int> scripted = checked_options(o);
  Session session(scene, o);

  claim_gl_platform("glfw");
  GlfwSession glfw;
  Window window(scene, o);    // destroyed last: the drawing's GL objects are freed in its context
  Drawing drawing(scene, o);
  session.start();

  Clock::time_point last = Clock::now();
  for (long frame = 0; !window.should_close() && (o.max_frames <= 0 || frame < o.max_frames); ++frame) {
    throw_if_interrupted();  // SIGINT / SIGTERM: the window closes as the stack unwinds
    handle_events(window, scripted, session);

    const Clock::time_point now = Clock::now();
    // Real time, except after a stall (a slow frame, a dragged window): then resume, don't race.
    const double wall_dt = std::min(0.25, std::chrono::duration<double>(now - last).count());
    last = now;
    session.advance(wall_dt, now);

    int width, height;
    glfwGetFramebufferSize(window.get(), &width, &height);
    drawing.move_camera(window.input(), height);
    drawing.draw(session, mjrRect{0, 0, width, height});
    glfwSwapBuffers(window.get());

    // At most about 60 frames per second even where swapping does not wait for the display.
    std::this_thread::sleep_until(now + std::chrono::milliseconds(16));
  }
}

}  // namespace armsim
