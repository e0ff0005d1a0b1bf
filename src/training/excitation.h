// Off-line training excitation of the paper (eq. 13): three armature voltages built from Gaussian
// bumps, MATLAB's two-sided Gaussian membership function gauss2mf, sines and slow exponentials,
// meant to be applied for 0-220 s (the paper samples it at 0.2 s).
#pragma once

#include <Eigen/Core>

namespace armsim {

// MATLAB's gauss2mf(x, [sig1 c1 sig2 c2]), reproduced exactly:
//   left  = exp(-(x-c1)^2 / (2 sig1^2)) if x <= c1, else 1
//   right = exp(-(x-c2)^2 / (2 sig2^2)) if x >= c2, else 1
//   result = left * right
// so it is 1 on [c1, c2] when c1 <= c2, and peaks below 1 when c1 > c2. Only sig^2 is used, so
// a negative sigma acts as its absolute value. Throws std::invalid_argument if a sigma is zero.
double gauss2mf(double x, double sig1, double c1, double sig2, double c2);

// The voltages [u1, u2, u3] (V) of eq. (13) at time t (s), each clipped to [-clip, clip]
// (the motors' 12 V limit; unclipped, u1 reaches about 16 V near t = 30 s).
Eigen::Vector3d paper_excitation_voltage(double t, double clip = 12.0);

}  // namespace armsim
