// What the comparison videos show (issue 14 item 2), read from frames rendered off-screen with
// SceneRenderer: the zoom inset tells controllers apart at a corner, every overlaid arm is drawn in
// its legend's colour, the payload never covers the hand, and the error plot's axis is one for all
// views and the whole video.
#include "support.h"
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <armsim/arm/model.h>
#include <armsim/arm/plant.h>
#include <armsim/render/decor.h>
#include <armsim/render/scene_renderer.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/run_recorder.h>
#include <armsim/sim/simulation.h>

namespace armsim {
namespace {

using Rgb = std::vector<unsigned char>;

// A recorded run of `controller` on the scene (the observer the videos use).
RunRecorder record_run(const Scene& scene, const std::string& controller, double seconds) {
  RunRecorder rec;
  RunOptions o;
  o.duration = seconds;
  o.observer = rec.observer();
  const RunResult r = run_scene(scene, controller, o);
  EXPECT_TRUE(r.complete) << controller << ": " << r.incomplete_reason;
  return rec;
}

// One recorded state of the scene's plant at joint angles q, carrying `payload_kg`.
RunRecorder record_still(const Scene& scene, const Eigen::VectorXd& q, double payload_kg = 0) {
  Plant plant(scene.plant_model.get());
  plant.reset(q, Eigen::VectorXd::Zero(q.size()));
  plant.set_payload_mass(payload_kg);
  RunRecorder rec;
  rec.observer()(plant, scene.path->sample(0));
  return rec;
}

Rgb frame_at(SceneRenderer& renderer, double t) {
  renderer.draw(t);
  Rgb rgb(static_cast<size_t>(3) * renderer.width() * renderer.height());
  renderer.read_rgb(rgb.data());
  return rgb;
}

// The colour at column x, row y from the top (read_rgb's rows).
std::array<double, 3> colour_at(const Rgb& rgb, int width, int x, int y) {
  const size_t i = 3 * (static_cast<size_t>(y) * width + x);
  return {static_cast<double>(rgb[i]), static_cast<double>(rgb[i + 1]), static_cast<double>(rgb[i + 2])};
}

// Chromaticity: the colour with its brightness divided out, so lighting that only shades a
// surface leaves it alone.
std::array<double, 3> chroma(const std::array<double, 3>& c) {
  const double sum = std::max(1e-9, c[0] + c[1] + c[2]);
  return {c[0] / sum, c[1] / sum, c[2] / sum};
}
std::array<double, 3> chroma(const float rgba[4]) { return chroma({rgba[0], rgba[1], rgba[2]}); }
double distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

// Pixels that differ by more than `threshold` in some channel between rectangle r (OpenGL
// coordinates, from the bottom left) of `a` and the same-sized rectangle at s of `b`.
long differing_pixels_in(const Rgb& a, const mjrRect& r, const Rgb& b, const mjrRect& s, int width, int height,
                      int threshold = 30) {
  long n = 0;
  for (int dy = 0; dy < r.height; ++dy)
    for (int dx = 0; dx < r.width; ++dx) {
      const auto ca = colour_at(a, width, r.left + dx, height - 1 - (r.bottom + dy));
      const auto cb = colour_at(b, width, s.left + dx, height - 1 - (s.bottom + dy));
      n += std::abs(ca[0] - cb[0]) > threshold || std::abs(ca[1] - cb[1]) > threshold ||
           std::abs(ca[2] - cb[2]) > threshold;
    }
  return n;
}

// The rectangle shrunk by `by` pixels on every side (the inset's frame is drawn around it).
mjrRect inner(const mjrRect& r, int by) {
  return mjrRect{r.left + by, r.bottom + by, r.width - 2 * by, r.height - 2 * by};
}

// Side by side on the rectangle, nmpc and ctc at the path's second corner (t = 10 s: 10 cm along
// u at 1 cm/s): in the zoom inset (10 mm across, centred on the reference) the two traces run
// differently, so the insets differ; two views of one recording have identical insets, so the
// difference is the controllers'.
TEST(VideoFrames, ZoomInsetTellsControllersApartAtACorner) {
  const Scene scene = load_validated_scene(resolve_scene_path("rectangle"));
  const double corner_t = 10.0;
  const RunRecorder nmpc = record_run(scene, "nmpc", corner_t + 0.5), ctc = record_run(scene, "ctc", corner_t + 0.5);
  const double nmpc_mm = nmpc.at(corner_t).error_mm(), ctc_mm = ctc.at(corner_t).error_mm();
  RecordProperty("nmpc_error_at_corner_mm", std::to_string(nmpc_mm));
  RecordProperty("ctc_error_at_corner_mm", std::to_string(ctc_mm));
  FrameOptions o;
  o.width = 480, o.height = 240, o.overlay = false;  // no text: it would differ with the error anyway
  ASSERT_GT(o.zoom_mm, 0);
  auto inset_difference = [&](const RunRecorder& left, const RunRecorder& right) {
    SceneRenderer renderer(scene, {{"left", &left}, {"right", &right}}, o);
    const Rgb rgb = frame_at(renderer, corner_t);
    const mjrRect a = renderer.zoom_rect(0), b = renderer.zoom_rect(1);
    EXPECT_GT(a.width, 40) << "no zoom inset";
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    return differing_pixels_in(rgb, inner(a, 1), rgb, inner(b, 1), o.width, o.height);
  };
  const long between = inset_difference(nmpc, ctc), same = inset_difference(ctc, ctc);
  RecordProperty("inset_pixels_differing", std::to_string(between));
  EXPECT_EQ(same, 0) << "one recording, two different insets";
  EXPECT_GT(between, 40) << "the insets of nmpc (" << nmpc_mm << " mm off) and ctc (" << ctc_mm
                         << " mm off) look alike at the corner";
}

// The palette gives a league's controllers (nine, the constant aside) colours of their own: every pair apart
// in RGB and in chromaticity (what tells overlaid arms apart under shading), repeating after nine.
TEST(Palette, NineColoursAllApart) {
  ASSERT_GE(kControllerColours, 9);
  for (int a = 0; a < kControllerColours; ++a)
    for (int b = a + 1; b < kControllerColours; ++b) {
      const float* x = controller_colour(a).rgba;
      const float* y = controller_colour(b).rgba;
      const double rgb = std::sqrt((x[0] - y[0]) * (x[0] - y[0]) + (x[1] - y[1]) * (x[1] - y[1]) + (x[2] - y[2]) * (x[2] - y[2]));
      EXPECT_GT(rgb, 0.2) << controller_colour(a).name << " and " << controller_colour(b).name;
      EXPECT_GT(distance(chroma(x), chroma(y)), 0.1) << controller_colour(a).name << " and " << controller_colour(b).name;
      EXPECT_NE(hex_colour(controller_colour(a)), hex_colour(controller_colour(b)));
    }
  EXPECT_STREQ(controller_colour(kControllerColours).name, controller_colour(0).name);
}

// The palette colour nearest to a seen colour by chromaticity, and how near.
std::pair<int, double> nearest_controller_colour(const std::array<double, 3>& seen) {
  std::pair<int, double> best{-1, std::numeric_limits<double>::infinity()};
  for (int c = 0; c < kControllerColours; ++c) {
    const double d = distance(chroma(seen), chroma(controller_colour(c).rgba));
    if (d < best.second) best = {c, d};
  }
  return best;
}

// Points on the axes of an arm's moving geoms at joint angles q (capsules and cylinders along
// their length, others at their centre), for sampling the arm's pixels.
std::vector<Eigen::Vector3d> arm_points(mjModel* model, mjData* data, const Eigen::VectorXd& q) {
  for (int k = 0; k < model->nq; ++k) data->qpos[k] = q[k];
  mj_kinematics(model, data);
  std::vector<Eigen::Vector3d> points;
  for (int g = 0; g < model->ngeom; ++g) {
    if (model->geom_bodyid[g] == 0 || model->geom_rgba[4 * g + 3] <= 0) continue;  // fixed, or hidden (payload)
    const Eigen::Vector3d centre(data->geom_xpos + 3 * g);
    const Eigen::Vector3d axis(data->geom_xmat[9 * g + 2], data->geom_xmat[9 * g + 5], data->geom_xmat[9 * g + 8]);
    const bool long_geom = model->geom_type[g] == mjGEOM_CAPSULE || model->geom_type[g] == mjGEOM_CYLINDER;
    for (double f = -0.8; f <= 0.81; f += 0.2)
      points.push_back(centre + (long_geom ? f * model->geom_size[3 * g + 1] : 0) * axis);
  }
  return points;
}

// Overlaid, nine arms (the most the overlay draws) fanned evenly about the waist (40 degrees apart): points
// on each arm's links, projected with the renderer's camera, show that controller's legend colour
// (chromaticity within 0.08, nearer to it than to any other colour of the palette) wherever no
// other arm is in front: at least five of each arm's 27.
TEST(VideoFrames, OverlaidArmsAreDrawnInTheirLegendColours) {
  const Scene scene = load_validated_scene(resolve_scene_path("rectangle"));
  const int arms = kMaxOverlaid;
  std::vector<RunRecorder> recs;
  std::vector<std::vector<Eigen::Vector3d>> points;
  ModelPtr model = copy_model(scene.plant_model.get());
  DataPtr data = make_data(model.get());
  for (int i = 0; i < arms; ++i) {
    Eigen::VectorXd q = scene.q0;
    q[0] += 2 * M_PI / arms * (i - (arms - 1) / 2.0);
    recs.push_back(record_still(scene, q));
    points.push_back(arm_points(model.get(), data.get(), q));
  }
  FrameOptions o;
  o.width = 480, o.height = 360, o.layout = Layout::kOverlay;
  o.camera = "oblique";  // from where no arm hides another altogether
  o.overlay = false;     // the legend's box would darken the arms under it
  std::vector<ViewSource> views;
  for (int i = 0; i < arms; ++i) views.push_back({"arm" + std::to_string(i), &recs[i]});
  SceneRenderer renderer(scene, views, o);
  const Rgb rgb = frame_at(renderer, 0);
  for (int i = 0; i < arms; ++i) {
    int matching = 0, in_frame = 0;
    std::string seen_colours;
    for (const Eigen::Vector3d& p : points[i]) {
      const std::optional<Eigen::Vector2d> px = renderer.pixel_of(p, i);
      if (!px || px->x() < 0 || px->x() >= o.width || px->y() < 0 || px->y() >= o.height) continue;
      ++in_frame;
      const auto seen = colour_at(rgb, o.width, static_cast<int>(px->x()), static_cast<int>(px->y()));
      const auto [nearest, how_near] = nearest_controller_colour(seen);
      matching += nearest == i && how_near < 0.08;
      seen_colours += fmt::format(" ({} {} {})", seen[0], seen[1], seen[2]);
    }
    RecordProperty(fmt::format("arm{}_points_in_its_colour", i), fmt::format("{} of {}", matching, in_frame));
    EXPECT_GE(matching, 5) << "arm " << i << " (legend: " << controller_colour(i).name << "): " << matching << " of "
                           << in_frame << " points in its colour; seen" << seen_colours;
  }
}

// The scenes with a payload event (the circle loads 8 kg at 25 s, the PUMA's 2 kg at 13 s, the
// planar arm's 1 kg at 10 s): the last state of a pid run, drawn with and without the payload from
// every camera: the payload shows (the frames differ), but the end-effector's pixel and its
// neighbours are the same in both, and not the payload's colour.
class Payload : public ::testing::TestWithParam<std::string> {};

TEST_P(Payload, NeverCoversTheHand) {
  const Scene scene = load_validated_scene(resolve_scene_path(GetParam()));
  const RunRecorder run = record_run(scene, "pid", scene.duration);
  const RecordedState& last = run.states().back();
  ASSERT_GT(last.payload_kg, 0) << "no payload at " << last.t << " s";
  const RunRecorder loaded = record_still(scene, last.q, last.payload_kg), empty = record_still(scene, last.q, 0);
  const mjModel* m = scene.plant_model.get();
  const int payload_geom = mj_name2id(m, mjOBJ_GEOM, "payload");
  ASSERT_GE(payload_geom, 0);
  const std::array<double, 3> payload_chroma = chroma(m->geom_rgba + 4 * payload_geom);

  for (const std::string& camera : camera_choices(m)) {
    FrameOptions o;
    o.width = 320, o.height = 240, o.overlay = false, o.camera = camera;
    auto frame = [&](const RunRecorder& pose, Eigen::Vector2d& hand_pixel) {
      SceneRenderer renderer(scene, {{"arm", &pose}}, o);
      const Rgb rgb = frame_at(renderer, 0);
      const std::optional<Eigen::Vector2d> px = renderer.pixel_of(pose.states()[0].ee, 0);
      EXPECT_TRUE(px) << camera << ": the hand is behind the camera";
      hand_pixel = px.value_or(Eigen::Vector2d(-1, -1));
      return rgb;
    };
    Eigen::Vector2d hand, hand_empty;
    const Rgb with_payload = frame(loaded, hand), without = frame(empty, hand_empty);
    ASSERT_LT((hand - hand_empty).norm(), 1e-9) << camera;
    const mjrRect all{0, 0, o.width, o.height};
    EXPECT_GT(differing_pixels_in(with_payload, all, without, all, o.width, o.height), 50)
        << camera << ": no payload drawn";
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        const int x = static_cast<int>(hand.x()) + dx, y = static_cast<int>(hand.y()) + dy;
        ASSERT_TRUE(x >= 0 && x < o.width && y >= 0 && y < o.height) << camera << ": the hand is out of the frame";
        const auto a = colour_at(with_payload, o.width, x, y), b = colour_at(without, o.width, x, y);
        EXPECT_LE(std::max({std::abs(a[0] - b[0]), std::abs(a[1] - b[1]), std::abs(a[2] - b[2])}), 12)
            << camera << ": the payload changes the hand's pixel (" << dx << "," << dy << ")";
        if (dx == 0 && dy == 0) {
          EXPECT_GT(distance(chroma(a), payload_chroma), 0.1)
              << camera << ": the hand's pixel has the payload's colour: " << a[0] << " " << a[1] << " " << a[2];
        }
      }
  }
}

INSTANTIATE_TEST_SUITE_P(VideoScenes, Payload, ::testing::Values("circle", "puma_circle", "planar_circle"));

// Side by side, ctc and constant on the rectangle (their errors span decades): every view's plot
// has the same axis, the same in every frame, covering the largest error; a log axis that reaches
// down below each controller's median error after the first second (steady errors are not flat
// on the bottom of the plot).
TEST(VideoFrames, OneErrorAxisForAllViewsAndFrames) {
  const Scene scene = load_validated_scene(resolve_scene_path("rectangle"));
  const double seconds = 4;
  const RunRecorder ctc = record_run(scene, "ctc", seconds), constant = record_run(scene, "constant", seconds);
  FrameOptions o;
  o.width = 640, o.height = 360, o.zoom_mm = 0;  // tall enough for the plot
  SceneRenderer renderer(scene, {{"ctc", &ctc}, {"constant", &constant}}, o);
  double top = 0;
  std::vector<double> medians;
  for (const RunRecorder* r : {&ctc, &constant}) {
    std::vector<double> steady;
    for (const RecordedState& s : r->states()) {
      top = std::max(top, s.error_mm());
      if (s.t >= 1) steady.push_back(s.error_mm());
    }
    std::nth_element(steady.begin(), steady.begin() + steady.size() / 2, steady.end());
    medians.push_back(steady[steady.size() / 2]);
  }
  const double low = *std::min_element(medians.begin(), medians.end());
  RecordProperty("largest_error_mm", std::to_string(top));
  RecordProperty("median_errors_after_1s_mm", std::to_string(medians[0]) + ", " + std::to_string(medians[1]));
  const ErrorAxis first = renderer.error_axis(0);
  RecordProperty("axis",
                 std::to_string(first.lo) + " .. " + std::to_string(first.hi) + (first.log ? " (log10 mm)" : " mm"));
  for (double t : {0.0, 0.5, 2.0, seconds - 0.1}) {
    frame_at(renderer, t);
    for (size_t v = 0; v < 2; ++v) {
      const ErrorAxis a = renderer.error_axis(v);
      EXPECT_EQ(a.lo, first.lo) << "view " << v << " at " << t << " s";
      EXPECT_EQ(a.hi, first.hi) << "view " << v << " at " << t << " s";
      EXPECT_EQ(a.log, first.log);
    }
  }
  ASSERT_GT(top, 100 * low) << "the errors do not span decades here";
  EXPECT_TRUE(first.log) << "errors from " << low << " to " << top << " mm on a linear axis";
  EXPECT_GE(std::pow(10.0, first.hi), top);
  for (double median : medians) EXPECT_LT(std::pow(10.0, first.lo), median) << "axis from 1e" << first.lo << " mm";
}

// A zoom inset of a negative, too large or undefined width is refused, naming --zoom (the command:
// exit 2).
TEST(VideoFrames, BadZoomWidthsAreRefused) {
  const Scene scene = load_validated_scene(resolve_scene_path("rectangle"));
  for (double mm : {-1.0, kMaxZoomMm * 2, std::nan("")}) {
    FrameOptions o;
    o.zoom_mm = mm;
    EXPECT_NE(test::input_error_of([&] { validate_frame_options(o, scene.plant_model.get(), 2); }).find("--zoom"),
              std::string::npos)
        << mm;
  }
  FrameOptions none;
  none.zoom_mm = 0;
  EXPECT_NO_THROW(validate_frame_options(none, scene.plant_model.get(), 2));
  const std::string out = test::temp_dir("bad_zoom") + "/v.mp4";
  const test::CommandResult r = test::run_armsim("render rectangle --duration 0.2 -q --zoom -1 --out " + out);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--zoom"), std::string::npos) << r.output;
}

// The "path" camera keeps the hand in view for the whole run, clear of the zoom inset: five narrow
// side-by-side views (96 x 360 pixels each, the three controllers' runs and two again) and two
// views with insets, of each shipped arm's circle and the rectangle, every recorded hand
// position of each controller within 15 cm of the path drawn inside its view, not under the inset. (An arm that
// collapses farther away is not followed: ctc under the circle's 8 kg payload sinks 48 cm.)
class PathCamera : public ::testing::TestWithParam<std::string> {};

TEST_P(PathCamera, KeepsEveryHandInView) {
  const Scene scene = load_validated_scene(resolve_scene_path(GetParam()));
  const std::vector<std::string> controllers = {"ctc", "pid", "nmpc"};
  std::vector<RunRecorder> runs;
  for (const std::string& c : controllers) runs.push_back(record_run(scene, c, scene.duration));
  // Five views too narrow for an inset; two views, each with one.
  for (const int n : {5, 2}) {
    FrameOptions o;
    o.width = n == 5 ? 480 : 640, o.height = 360;
    std::vector<ViewSource> views;
    for (int i = 0; i < n; ++i) views.push_back({controllers[i % runs.size()], &runs[i % runs.size()]});
    SceneRenderer renderer(scene, views, o);
    renderer.draw(0);  // the camera does not move: one frame places every point
    const int view_width = o.width / n;
    for (int i = 0; i < n; ++i) {
      const RunRecorder& run = *views[i].run;
      const mjrRect inset = renderer.zoom_rect(i);
      EXPECT_EQ(inset.width > 0, n == 2) << n << " views";
      long outside = 0, under_inset = 0, near = 0;
      for (const RecordedState& s : run.states()) {
        if (scene.path->distance(s.ee) > 0.15) continue;
        ++near;
        const std::optional<Eigen::Vector2d> px = renderer.pixel_of(s.ee, i);
        const double column = px ? px->x() - static_cast<double>(i) * view_width : -1;
        outside += !px || column < 0 || column >= view_width || px->y() < 0 || px->y() >= o.height;
        under_inset += px && px->x() >= inset.left && px->x() < inset.left + inset.width &&
                       o.height - px->y() >= inset.bottom && o.height - px->y() < inset.bottom + inset.height;
      }
      EXPECT_GT(near, static_cast<long>(run.states().size() / 3)) << views[i].label;
      EXPECT_EQ(outside, 0) << n << " views, " << views[i].label << ": " << outside << " of " << near
                            << " hand positions outside the view";
      EXPECT_EQ(under_inset, 0) << n << " views, " << views[i].label << ": " << under_inset << " of " << near
                                << " hand positions under the zoom inset";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(VideoScenes, PathCamera,
                         ::testing::Values("rectangle", "circle", "puma_circle", "planar_circle"));

// The drawn floor is below every geom of every shipped arm in 3000 random poses within the joint
// ranges (an arm that sinks stays above it), and lowering it leaves the model it was copied from
// alone.
TEST(VideoFrames, DrawnFloorIsBelowEveryPose) {
  for (const char* file : {"models/arm3.xml", "models/puma560.xml", "models/planar2.xml"}) {
    const ModelPtr simulated = load_arm_model(test::source_path(file));
    ModelPtr drawn = copy_model(simulated.get());
    lower_floor_below_reach(drawn.get());
    double floor = std::numeric_limits<double>::infinity();
    for (int g = 0; g < drawn->ngeom; ++g)
      if (drawn->geom_type[g] == mjGEOM_PLANE) {
        floor = std::min(floor, drawn->geom_pos[3 * g + 2]);
        EXPECT_LE(drawn->geom_pos[3 * g + 2], simulated->geom_pos[3 * g + 2]) << file;
      }
    ASSERT_TRUE(std::isfinite(floor)) << file << ": no floor";
    DataPtr data = make_data(drawn.get());
    std::mt19937 rng(11);
    double lowest = std::numeric_limits<double>::infinity();
    for (int pose = 0; pose < 3000; ++pose) {
      for (int j = 0; j < drawn->njnt; ++j) {
        std::uniform_real_distribution<double> angle(drawn->jnt_range[2 * j], drawn->jnt_range[2 * j + 1]);
        data->qpos[drawn->jnt_qposadr[j]] = angle(rng);
      }
      mj_kinematics(drawn.get(), data.get());
      for (int g = 0; g < drawn->ngeom; ++g)
        if (drawn->geom_type[g] != mjGEOM_PLANE)
          lowest = std::min(lowest, data->geom_xpos[3 * g + 2] - drawn->geom_rbound[g]);
    }
    RecordProperty(std::string(file) + "_floor_m", std::to_string(floor));
    RecordProperty(std::string(file) + "_lowest_sampled_m", std::to_string(lowest));
    EXPECT_LT(floor, lowest) << file;
    // The simulated model's own floor is untouched.
    const ModelPtr again = load_arm_model(test::source_path(file));
    for (int g = 0; g < again->ngeom; ++g)
      EXPECT_EQ(simulated->geom_pos[3 * g + 2], again->geom_pos[3 * g + 2]) << file;
  }
}

}  // namespace
}  // namespace armsim
