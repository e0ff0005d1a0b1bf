// `nmpc-plus`: the neuro-NMPC beyond the paper. The same networks, on-line learning, cost, solver
// and constraints as `nmpc` (neuro_nmpc.h, nmpc.h), reading the same [controllers.nmpc] table
// (so it runs with each scene's horizons and sample time), with other defaults for the keys the
// table leaves out. Each change was kept only if it measured better on the shipped scenes; its
// defaults were then frozen. The rows below are `armsim run SCENE -c nmpc` with the key set in the
// scene's [controllers.nmpc] table (README, "A fair contest", has the league of all controllers).
//
// Kept: a position term that never vanishes. Eq. (41) weights position only far from the path
// and velocity only near it (weights_near = [0, 30]), so once within 1.4 mm nothing pulls the
// hand back onto the reference: the lag along the path and the drift across it stay, and even the
// oracle nmpc-model sits at 0.85 mm RMS on the circle. weights_near = [300, 30] keeps position in
// the cost near the path: phi_p normalises D_p over 0.1 m, so 300 phi_p(1 mm) = 2.9 against
// 30 phi_v(1 mm/s) = 0.59, position counting 5 times as much as velocity at those sizes.
// MSE after reaching (mm^2), nmpc -> nmpc-plus: rectangle 0.354 -> 0.158, circle before its
// payload (24 s) 0.69 -> 0.032, with it 2.87 -> 1.91, helix 2.12 -> 1.36, pick_place 1.64 -> 0.38,
// figure8 1.02 -> 0.12, trajectory 0.72 -> 0.024, spline 0.58 -> 0.035, PUMA circle 1.25 -> 1.11,
// PUMA rectangle 0.87 -> 0.36. Q = 100 / 1000 / 3000 / 10000 on the circle's first 24 s: 0.050 /
// 0.035 / 0.044 / 0.069 (300: 0.032).
//
// Kept: the speed limit in the predictions tightened by the model's recent one-step speed error
// (`speed_margin`, nmpc.h). eq. (12)'s constraint holds at the predicted instants of the model;
// the plant's own speeds run above it by the model's error. On the PUMA (50 ms samples, six
// networks) the fastest joint after the first second went 43.6 -> 38.2 deg/s (puma_circle) and
// 39.1 -> 36.2 (puma_rectangle), MSE 1.109 -> 1.106 and 0.363 -> 0.411 mm^2 (within the run-to-run
// sensitivity); the paper arm's scenes, far from the limit after the first second (at most 29.8
// deg/s, on the circle's payload), did not move beyond that sensitivity. It does not reach 36 deg/s
// on the PUMA: a fixed back-off on top (qdot_max_deg_s 32) gave 34.4 / 33.8 deg/s, but 30 gave
// 41.1 on the PUMA rectangle, so a back-off does not bound the plant's speed reliably and none
// is kept.
//
// Kept since the league judges every run by the scene's limit (issue 26: never above 1.05 x it over
// the whole run): without a qdot_max_deg_s of its own, nmpc-plus plans under 0.7 of the scene's
// joint_speed_limit_deg_s. At 35 deg/s it reached 39-44 deg/s on nine of ten scenes; at 24 deg/s
// (0.7) rectangle 28.9, pick_place 33.7, puma_circle 28.4 deg/s, MSE 0.167 / 0.339 / 0.710 mm^2
// (from 0.164 / 0.376 / 0.679). At 28 (0.8) pick_place still reached 37.4.
//
// Measured and not kept: a smooth blend of the two weight sets in D_p instead of the switch
// (circle 1.91 -> 2.23, PUMA circle 1.11 -> 1.61; the code was removed); a terminal weight of 3
// on the last stage (rectangle 0.158 -> 0.243; removed); tighter solver tolerances (xtol_rel
// 1e-5, ftol_rel 1e-7: rectangle 0.158 -> 0.140, but the median sample 59 -> 187 us, past the
// 100 us budget; the keys exist); offset-free prediction (the `offset_free` key: changes of -7 %
// to +20 % across the scenes, within the 5-12 % by which a single NMPC run moves under a 1e-16 m
// change of its reference; kept as a key, off).
#pragma once

#include <memory>

#include <armsim/controllers/controller.h>
#include <armsim/controllers/nmpc/nmpc.h>

namespace armsim {

// The share of the scene's joint speed limit nmpc-plus plans under (above).
constexpr double kNmpcPlusSpeedShare = 0.7;
// nmpc-plus's defaults: NmpcSettings{} with the changes above.
NmpcSettings nmpc_plus_defaults();
// For `armsim list`, with those defaults.
std::string nmpc_plus_summary();
std::unique_ptr<Controller> make_neuro_nmpc_plus(const ControllerSetup& setup);

}  // namespace armsim
