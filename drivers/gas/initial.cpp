#include "drivers/gas/initial.hpp"

#include <cmath>
#include <numbers>

namespace pmf::drivers::gas {

BeckerProfile::BeckerProfile(double mach, double gamma, double mu, double x0) : m_g(gamma), m_x0(x0) {
    require(mach > 1, "BeckerProfile", "Mach number ", mach, " must exceed 1");
    require(mu > 0, "BeckerProfile", "viscosity ", mu, " must be positive");
    const double g = gamma;
    m_u1 = mach; // upstream ρ = 1, c = 1
    m_u2 = m_u1 * ((g - 1) * mach * mach + 2) / ((g + 1) * mach * mach);
    m_m = m_u1;
    m_H = g / (g - 1) * (1 / g) + 0.5 * m_u1 * m_u1;
    m_C = 8 * g * mu / (3 * m_m * (g + 1) * (m_u1 - m_u2));
    m_shift = 0;
    m_shift = position(0.5 * (m_u1 + m_u2));
}

double BeckerProfile::position(double u) const {
    return m_x0 + m_C * (m_u1 * std::log(m_u1 - u) - m_u2 * std::log(u - m_u2)) - m_shift;
}

Primitive1D BeckerProfile::at(double x) const {
    // position(u) decreases from +∞ (u → u2) to −∞ (u → u1)
    double lo = m_u2, hi = m_u1;
    for (int it = 0; it < 200 && hi - lo > 1e-16 * m_u1; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (mid <= m_u2 || mid >= m_u1) break;
        if (position(mid) > x) lo = mid;
        else hi = mid;
    }
    const double u = 0.5 * (lo + hi);
    const double h = m_H - 0.5 * u * u;
    const double rho = m_m / u;
    return {rho, u, rho * (m_g - 1) / m_g * h};
}

template <int D>
void InitialCondition::primitive(const std::array<double, D>& x, const std::array<double, D>& lo,
                                 const std::array<double, D>& len, double* out) const {
    using std::numbers::pi;
    for (int d = 0; d < D + 2; ++d) out[d] = 0;
    const double xi = (x[0] - lo[0]) / len[0];
    const double eta = D == 2 ? (x[D - 1] - lo[D - 1]) / len[D - 1] : 0.0;
    if (type == "riemann") {
        const Primitive1D& s = x[0] < x0 ? left : right;
        out[0] = s.rho, out[1] = s.u, out[D + 1] = s.p;
    } else if (type == "riemann2d") {
        const bool east = x[0] >= centre[0], north = D == 2 && x[D - 1] >= centre[1];
        const auto& q = quadrants[north ? (east ? 0 : 1) : (east ? 3 : 2)];
        out[0] = q[0], out[1] = q[1];
        if constexpr (D == 2) out[2] = q[2];
        out[D + 1] = q[3];
    } else if (type == "shu_osher") {
        if (x[0] < x0) out[0] = left.rho, out[1] = left.u, out[D + 1] = left.p;
        else out[0] = 1 + amplitude * std::sin(5 * x[0]), out[D + 1] = 1;
    } else if (type == "density_wave") {
        out[0] = density * (1 + amplitude * std::sin(2 * pi * xi));
        for (int d = 0; d < D; ++d) out[1 + d] = velocity[d];
        out[D + 1] = pressure;
    } else if (type == "acoustic_wave") {
        const double s = std::sin(2 * pi * xi), c0 = std::sqrt(gamma * pressure / density);
        out[0] = density * (1 + amplitude * s);
        out[1] = c0 * amplitude * s;
        out[D + 1] = pressure * (1 + gamma * amplitude * s);
    } else if (type == "taylor_green") {
        out[0] = density;
        out[1] = amplitude * std::sin(2 * pi * xi) * std::cos(2 * pi * eta);
        if constexpr (D == 2) out[2] = -amplitude * std::cos(2 * pi * xi) * std::sin(2 * pi * eta);
        out[D + 1] = pressure + density * amplitude * amplitude / 4 * (std::cos(4 * pi * xi) + std::cos(4 * pi * eta));
    } else if (type == "viscous_shock") {
        const auto s = BeckerProfile(mach, gamma, mu, x0).at(x[0]);
        out[0] = s.rho, out[1] = s.u, out[D + 1] = s.p;
    } else {
        fail("gas::InitialCondition", "unknown initial.type '", type, "'");
    }
}

template void InitialCondition::primitive<1>(const std::array<double, 1>&, const std::array<double, 1>&,
                                             const std::array<double, 1>&, double*) const;
template void InitialCondition::primitive<2>(const std::array<double, 2>&, const std::array<double, 2>&,
                                             const std::array<double, 2>&, double*) const;

} // namespace pmf::drivers::gas
