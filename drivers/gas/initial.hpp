// Initial conditions of the gas scenes (initial.type) as primitive fields (ρ, u, p), and Becker's
// exact steady viscous shock profile (Pr = 3/4, constant μ).
//
//   riemann        1D (or planar 2D along x): initial.left / initial.right = [ρ, u, p], split at initial.x0
//   riemann2d      2D four-quadrant problem: initial.ne / nw / sw / se = [ρ, u, v, p] about initial.centre
//   shu_osher      Shu & Osher 1989: [ρ, u, p] = initial.left for x < initial.x0, else
//                  [1 + initial.amplitude · sin(5x), 0, 1] (the standard case: left = [3.857143,
//                  2.629369, 10.33333], x0 = −4, amplitude 0.2 on [−5, 5])
//   density_wave   ρ = initial.density (1 + a sin 2πξ), u = initial.velocity, p = initial.pressure,
//                  ξ = (x − lo)/L along x (an exact translation of the Euler equations)
//   acoustic_wave  ρ = ρ0(1 + a s), u = c0 a s, p = p0(1 + γ a s), s = sin 2πξ (steepens into shocks)
//   taylor_green   2D: u = a sin 2πξ cos 2πη, v = −a cos 2πξ sin 2πη, ρ = ρ0,
//                  p = p0 + ρ0 a²/4 (cos 4πξ + cos 4πη)
//   viscous_shock  1D Becker profile of a Mach initial.mach shock at rest centred at initial.x0;
//                  upstream ρ = 1, p = 1/γ (c = 1), u = M.
// Discontinuous conditions are cell-averaged (conservative variables over each node's dual cell,
// 8 sub-samples per axis); smooth ones are sampled at the nodes.
#pragma once
#include "drivers/gas/riemann_exact.hpp"

#include <array>
#include <string>
#include <vector>

namespace pmf::drivers::gas {

/// Becker (1922) steady viscous shock for Pr = 3/4: the total enthalpy H is constant and
///   x − x0 = C [u1 ln(u1 − u) − u2 ln(u − u2)] + const,  C = 8γμ / (3 m (γ + 1)(u1 − u2)),
/// with m = ρ1 u1; the constant puts u = (u1 + u2)/2 at x0. u(x) by bisection.
class BeckerProfile {
  public:
    BeckerProfile(double mach, double gamma, double mu, double x0);
    Primitive1D at(double x) const;
    double u_upstream() const { return m_u1; }
    double u_downstream() const { return m_u2; }

  private:
    double position(double u) const;
    double m_g, m_x0, m_u1, m_u2, m_m, m_H, m_C, m_shift = 0;
};

struct InitialCondition {
    std::string type = "riemann";
    Primitive1D left{1, 0, 1}, right{0.125, 0, 0.1};
    double x0 = 0.5;
    std::array<std::array<double, 4>, 4> quadrants{}; ///< ne, nw, sw, se: ρ, u, v, p
    std::array<double, 2> centre{0.5, 0.5};
    double amplitude = 0.1, density = 1, pressure = 1, mach = 2;
    std::vector<double> velocity{0, 0};
    double gamma = 1.4, mu = 0;

    bool discontinuous() const { return type == "riemann" || type == "riemann2d" || type == "shu_osher"; }
    /// Primitives at x: out = ρ, u_0..u_{D−1}, p. lo/len: the domain, for the periodic waves.
    template <int D>
    void primitive(const std::array<double, D>& x, const std::array<double, D>& lo, const std::array<double, D>& len,
                   double* out) const;
};

} // namespace pmf::drivers::gas
