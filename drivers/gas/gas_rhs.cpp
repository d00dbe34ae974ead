#include "drivers/gas/gas_rhs.hpp"

#include "engine/error.hpp"
#include "kernels/operators.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace pmf::drivers::gas {

Limiter parse_limiter(std::string_view s) {
    if (s == "minmod") return Limiter::minmod;
    if (s == "van_leer") return Limiter::van_leer;
    if (s == "mc") return Limiter::mc;
    fail("gas::parse_limiter", "unknown limiter '", s, "'; allowed: minmod, van_leer, mc");
}

namespace {

/// Index range of the faces along `axis`: face i sits between node i and node i + e_axis; faces
/// −1 .. n−1 along the axis (the first and last straddle the boundary nodes' mirror images),
/// interior nodes across.
struct FaceRange {
    int i0, i1, j0, j1;
};
template <int D>
FaceRange faces(const MeshView<D>& v, int axis) {
    if constexpr (D == 1) return {-1, v.n[0], 0, 1};
    else return axis == 0 ? FaceRange{-1, v.n[0], 0, v.n[1]} : FaceRange{0, v.n[0], -1, v.n[1]};
}

/// r[c] (+)= (f[c](node − e_a) − f[c](node))/h_a over the interior, for components [c0, c1).
template <int D>
void flux_difference(const MeshView<D>& f, const MeshView<D>& r, int axis, double h, int c0, int c1, bool accumulate) {
    const std::ptrdiff_t sa = f.stride[axis];
    const real ih = real(1 / h);
    for_rows<D>(0, D == 1 ? 1 : r.n[D - 1], [&](int j) {
        const std::ptrdiff_t o = row(r, j);
        for (int c = c0; c < c1; ++c) {
            const real* fc = f.comp(c) + o;
            real* rc = r.comp(c) + o;
            for (int i = 0; i < r.n[0]; ++i) {
                const real v = (fc[i - sa] - fc[i]) * ih;
                rc[i] = accumulate ? rc[i] + v : v;
            }
        }
    });
}

inline double limited_slope(Limiter l, double a, double b) {
    if (a * b <= 0) return 0;
    switch (l) {
    case Limiter::minmod: return std::abs(a) < std::abs(b) ? a : b;
    case Limiter::van_leer: return 2 * a * b / (a + b);
    case Limiter::mc: {
        const double m = std::min({2 * std::abs(a), 2 * std::abs(b), 0.5 * std::abs(a + b)});
        return a > 0 ? m : -m;
    }
    }
    return 0;
}

} // namespace

void hllc_flux(const double* wl, const double* wr, double gamma, double* f) {
    const double g = gamma;
    const double rl = wl[0], ul = wl[1], vl = wl[2], pl = wl[3];
    const double rr = wr[0], ur = wr[1], vr = wr[2], pr = wr[3];
    const double el = pl / (g - 1) + 0.5 * rl * (ul * ul + vl * vl);
    const double er = pr / (g - 1) + 0.5 * rr * (ur * ur + vr * vr);
    const double cl = std::sqrt(g * pl / rl), cr = std::sqrt(g * pr / rr);
    // Roe averages for the Einfeldt wave-speed bounds
    const double sl_ = std::sqrt(rl), sr_ = std::sqrt(rr), wsum = 1 / (sl_ + sr_);
    const double ut = (sl_ * ul + sr_ * ur) * wsum, vt = (sl_ * vl + sr_ * vr) * wsum;
    const double ht = (sl_ * (el + pl) / rl + sr_ * (er + pr) / rr) * wsum;
    const double ct = std::sqrt(std::max((g - 1) * (ht - 0.5 * (ut * ut + vt * vt)), 0.0));
    const double SL = std::min(ul - cl, ut - ct), SR = std::max(ur + cr, ut + ct);
    if (SL >= 0) {
        f[0] = rl * ul, f[1] = rl * ul * ul + pl, f[2] = rl * ul * vl, f[3] = (el + pl) * ul;
        return;
    }
    if (SR <= 0) {
        f[0] = rr * ur, f[1] = rr * ur * ur + pr, f[2] = rr * ur * vr, f[3] = (er + pr) * ur;
        return;
    }
    const double ml = rl * (SL - ul), mr = rr * (SR - ur);
    const double ss = (pr - pl + ul * ml - ur * mr) / (ml - mr);
    if (ss >= 0) { // F*L = FL + SL (U*L − UL)
        const double k = ml / (SL - ss);
        const double us[4] = {k, k * ss, k * vl, k * (el / rl + (ss - ul) * (ss + pl / ml))};
        f[0] = rl * ul + SL * (us[0] - rl);
        f[1] = rl * ul * ul + pl + SL * (us[1] - rl * ul);
        f[2] = rl * ul * vl + SL * (us[2] - rl * vl);
        f[3] = (el + pl) * ul + SL * (us[3] - el);
    } else {
        const double k = mr / (SR - ss);
        const double us[4] = {k, k * ss, k * vr, k * (er / rr + (ss - ur) * (ss + pr / mr))};
        f[0] = rr * ur + SR * (us[0] - rr);
        f[1] = rr * ur * ur + pr + SR * (us[1] - rr * ur);
        f[2] = rr * ur * vr + SR * (us[2] - rr * vr);
        f[3] = (er + pr) * ur + SR * (us[3] - er);
    }
}

template <int D>
void mirror_wall_fluxes(const MeshView<D>& f, int axis, const Boundaries<D>& b, int c0, int c1) {
    const std::ptrdiff_t sa = f.stride[axis];
    const int n = f.n[axis];
    for (int side = 0; side < 2; ++side) {
        if (!b.wall(axis, side)) continue;
        // face index of the image face and of the first interior face along the axis
        const int ghost = side == 0 ? -1 : n - 1, inner = side == 0 ? 0 : n - 2;
        for (int c = c0; c < c1; ++c) {
            const real sign = b.rule(c, axis, side) == Rule::odd ? real(1) : real(-1);
            real* q = f.comp(c);
            if constexpr (D == 1) {
                q[ghost] = sign * q[inner];
            } else {
                const int t = 1 - axis, nt = f.n[t];
                const std::ptrdiff_t st = f.stride[t];
                for (int k = 0; k < nt; ++k) q[k * st + ghost * sa] = sign * q[k * st + inner * sa];
            }
        }
    }
}

template <int D>
void pressure_rhs(const Grid<D>& g, const MeshView<D>& u, const MeshView<D>& w, const MeshView<D>& r, const Gas& gas,
                RhsScratch<D>& s) {
    // p·u_d over the interior and one ghost layer (w has its ghosts), then the centred operators
    auto pu = s.pu.view();
    const int j0 = D == 1 ? 0 : -1, j1 = D == 1 ? 1 : u.n[D - 1] + 1;
    for_rows<D>(j0, j1, [&](int j) {
        const std::ptrdiff_t o = row(u, j);
        const real* p = w.comp(D) + o;
        for (int d = 0; d < D; ++d) {
            const real* vel = w.comp(d) + o;
            real* q = pu.comp(d) + o;
            for (int i = -1; i < u.n[0] + 1; ++i) q[i] = p[i] * vel[i];
        }
    });
    kernels::gradient<D>(g, w, D, r, c_mom(0), 2);     // r[m_d] = ∂_d p
    kernels::divergence<D>(g, pu, 0, r, c_energy<D>, 2); // r[E] = ∇·(p u)
    for_rows<D>(0, D == 1 ? 1 : r.n[D - 1], [&](int j) {
        const std::ptrdiff_t o = row(r, j);
        real* rho = r.comp(c_rho) + o;
        for (int i = 0; i < r.n[0]; ++i) rho[i] = 0;
        for (int c = 1; c < ncomp<D>; ++c) {
            real* q = r.comp(c) + o;
            for (int i = 0; i < r.n[0]; ++i) q[i] = -q[i];
        }
    });
    (void)u, (void)gas;
}

template <int D>
void add_viscous(const Grid<D>& g, const MeshView<D>& w, const MeshView<D>& r, const Gas& gas, const Boundaries<D>& b,
                 RhsScratch<D>& s) {
    auto f = s.flux.view();
    const real mu = real(gas.viscous ? gas.mu : 0.0), k = real(gas.conductivity());
    const bool visc = gas.viscous;
    const real two_thirds = real(2.0 / 3.0);
    for (int a = 0; a < D; ++a) {
        const FaceRange fr = faces(w, a);
        const std::ptrdiff_t sa = w.stride[a];
        const std::ptrdiff_t st = D == 2 ? w.stride[1 - a] : 0;
        const real ihn = real(1 / g.h[a]);
        const real iht = D == 2 ? real(0.25 / g.h[1 - a]) : real(0);
        for_rows<D>(fr.j0, fr.j1, [&](int j) {
            // one face per i, between node P = i and Q = i + e_a; straight loops over the row
            const std::ptrdiff_t o = row(w, j);
            const real* th = w.comp(D + 1) + o;
            real* fe = f.comp(c_energy<D>) + o;
            if (!visc) {
                for (int i = fr.i0; i < fr.i1; ++i) fe[i] = k * (th[i + sa] - th[i]) * ihn;
                return;
            }
            if constexpr (D == 1) {
                const real* u = w.comp(0) + o;
                real* fm = f.comp(c_mom(0)) + o;
                for (int i = fr.i0; i < fr.i1; ++i) {
                    const real txx = real(4.0 / 3.0) * mu * (u[i + 1] - u[i]) * ihn;
                    fm[i] = txx;
                    fe[i] = txx * real(0.5) * (u[i] + u[i + 1]) + k * (th[i + 1] - th[i]) * ihn;
                }
            } else {
                // n: the velocity component normal to the face, t: the tangential one
                const real* un = w.comp(a) + o;
                const real* ut = w.comp(1 - a) + o;
                real* fn = f.comp(c_mom(a)) + o;
                real* ft = f.comp(c_mom(1 - a)) + o;
                for (int i = fr.i0; i < fr.i1; ++i) {
                    const std::ptrdiff_t q = i + sa;
                    const real dun_n = (un[q] - un[i]) * ihn, dut_n = (ut[q] - ut[i]) * ihn;
                    const real dun_t = ((un[i + st] - un[i - st]) + (un[q + st] - un[q - st])) * iht;
                    const real dut_t = ((ut[i + st] - ut[i - st]) + (ut[q + st] - ut[q - st])) * iht;
                    const real tnn = mu * (2 * dun_n - two_thirds * (dun_n + dut_t));
                    const real tnt = mu * (dut_n + dun_t);
                    fn[i] = tnn;
                    ft[i] = tnt;
                    fe[i] = real(0.5) * (tnn * (un[i] + un[q]) + tnt * (ut[i] + ut[q])) + k * (th[q] - th[i]) * ihn;
                }
            }
        });
        // ∇·F: node i gets (F_{i+½} − F_{i−½})/h = −flux_difference
        const int c0 = visc ? c_mom(0) : c_energy<D>;
        mirror_wall_fluxes<D>(f, a, b, c0, ncomp<D>);
        for_rows<D>(0, D == 1 ? 1 : r.n[D - 1], [&](int j) {
            const std::ptrdiff_t o = row(r, j);
            for (int c = c0; c < ncomp<D>; ++c) {
                const real* fc = f.comp(c) + o;
                real* rc = r.comp(c) + o;
                for (int i = 0; i < r.n[0]; ++i) rc[i] += (fc[i] - fc[i - sa]) * ihn;
            }
        });
    }
}

/// Along `axis`, for every face of faces(): the MUSCL states either side of the NV quantities
/// whose row pointers rows(o) gives (nullptr: skipped, states 0), x_L = x_i + ½ s_i and x_R =
/// x_{i+1} − ½ s_{i+1} with limited slopes s; f(o, i, x_L, x_R) for the face between nodes i and
/// i + e_axis of the row at offset o. Then the face fluxes f wrote are mirrored at walls and
/// differenced into r.
template <int NV, int D, class Rows, class F>
void muscl_flux_difference(const Grid<D>& g, const MeshView<D>& w, const MeshView<D>& r, int axis, Limiter lim,
                           const Boundaries<D>& b, RhsScratch<D>& s, Rows&& rows, F&& f) {
    const FaceRange fr = faces(w, axis);
    const std::ptrdiff_t sa = w.stride[axis];
    for_rows<D>(fr.j0, fr.j1, [&](int j) {
        const std::ptrdiff_t o = row(w, j);
        const std::array<const real*, NV> q = rows(o);
        for (int i = fr.i0; i < fr.i1; ++i) {
            double wl[NV] = {}, wr[NV] = {};
            for (int v = 0; v < NV; ++v) {
                if (!q[v]) continue;
                const real* x = q[v] + i;
                const double d0 = x[0] - x[-sa], d1 = x[sa] - x[0], d2 = x[2 * sa] - x[sa];
                wl[v] = x[0] + 0.5 * limited_slope(lim, d0, d1);
                wr[v] = x[sa] - 0.5 * limited_slope(lim, d1, d2);
            }
            f(o + i, wl, wr);
        }
    });
    mirror_wall_fluxes<D>(s.flux.view(), axis, b, 0, ncomp<D>);
    flux_difference<D>(s.flux.view(), r, axis, g.h[axis], 0, ncomp<D>, axis > 0);
}

template <int D>
void acoustic_rhs(const Grid<D>& g, const MeshView<D>& u, const MeshView<D>& w, const MeshView<D>& r, const Gas& gas,
                  Limiter lim, const Boundaries<D>& b, RhsScratch<D>& s) {
    auto f = s.flux.view();
    const double gamma = gas.gamma;
    for (int a = 0; a < D; ++a) {
        // states: ρ, u_a, p
        auto rows = [&](std::ptrdiff_t o) { return std::array<const real*, 3>{u.comp(c_rho) + o, w.comp(a) + o, w.comp(D) + o}; };
        muscl_flux_difference<3>(g, w, r, a, lim, b, s, rows, [&](std::ptrdiff_t k, const double* wl, const double* wr) {
            // A limited reconstruction keeps ρ, p between neighbouring node values (> 0).
            const double zl = std::sqrt(gamma * wl[2] * wl[0]), zr = std::sqrt(gamma * wr[2] * wr[0]);
            const double iz = 1 / (zl + zr);
            const double us = (zl * wl[1] + zr * wr[1] - (wr[2] - wl[2])) * iz;
            const double ps = (zr * wl[2] + zl * wr[2] - zl * zr * (wr[1] - wl[1])) * iz;
            for (int c = 0; c < ncomp<D>; ++c) f.comp(c)[k] = 0;
            f.comp(c_mom(a))[k] = real(ps);
            f.comp(c_energy<D>)[k] = real(ps * us);
        });
    }
}

template <int D>
void tvd_rhs(const Grid<D>& g, const MeshView<D>& u, const MeshView<D>& w, const MeshView<D>& r, const Gas& gas,
             Limiter lim, const Boundaries<D>& b, RhsScratch<D>& s) {
    auto f = s.flux.view();
    const double gamma = gas.gamma;
    for (int a = 0; a < D; ++a) {
        const int t = D == 2 ? 1 - a : -1;
        // states: ρ, u_a, u_t, p
        auto rows = [&](std::ptrdiff_t o) {
            return std::array<const real*, 4>{u.comp(c_rho) + o, w.comp(a) + o, t >= 0 ? w.comp(t) + o : nullptr,
                                              w.comp(D) + o};
        };
        muscl_flux_difference<4>(g, w, r, a, lim, b, s, rows, [&](std::ptrdiff_t k, const double* wl, const double* wr) {
            double fl[4];
            hllc_flux(wl, wr, gamma, fl);
            f.comp(c_rho)[k] = real(fl[0]);
            f.comp(c_mom(a))[k] = real(fl[1]);
            if (t >= 0) f.comp(c_mom(t))[k] = real(fl[2]);
            f.comp(c_energy<D>)[k] = real(fl[3]);
        });
    }
}


template <int D>
void add_fourth_order_dissipation(const Grid<D>& g, const MeshView<D>& u, const MeshView<D>& w, const MeshView<D>& r,
                                  const Gas& gas, double kappa4, const MeshView<D>* chi, const Boundaries<D>& b,
                                  RhsScratch<D>& s) {
    auto f = s.flux.view();
    auto cs = s.sound.view();
    const real k4 = real(kappa4), gamma = real(gas.gamma);
    {
        // sound speed over the interior and 1 ghost layer
        const int j0 = D == 1 ? 0 : -1, j1 = D == 1 ? 1 : u.n[D - 1] + 1;
        for_rows<D>(j0, j1, [&](int j) {
            const std::ptrdiff_t o = row(w, j);
            const real* th = w.comp(D + 1) + o;
            real* c = cs.comp(0) + o;
            for (int i = -1; i < u.n[0] + 1; ++i) c[i] = std::sqrt(gamma * std::max(th[i], real(0)));
        });
    }
    (void)g;
    for (int a = 0; a < D; ++a) {
        const FaceRange fr = faces(w, a);
        const std::ptrdiff_t sa = w.stride[a];
        for_rows<D>(fr.j0, fr.j1, [&](int j) {
            const std::ptrdiff_t o = row(w, j);
            const real* va = w.comp(a) + o;
            const real* c = cs.comp(0) + o;
            const real* x = chi ? chi->comp(0) + o : nullptr;
            real coef[1024];
            for (int i0 = fr.i0; i0 < fr.i1; i0 += 1024) {
                const int i1 = std::min(fr.i1, i0 + 1024);
                for (int i = i0; i < i1; ++i) {
                    const real lam = std::max(std::abs(va[i]) + c[i], std::abs(va[i + sa]) + c[i + sa]);
                    const real off = x ? real(1) - std::max(x[i], x[i + sa]) : real(1);
                    coef[i - i0] = k4 * lam * off;
                }
                for (int q = 0; q < ncomp<D>; ++q) {
                    const real* v = u.comp(q) + o;
                    real* fq = f.comp(q) + o;
                    for (int i = i0; i < i1; ++i)
                        fq[i] = coef[i - i0] * (v[i + 2 * sa] - 3 * v[i + sa] + 3 * v[i] - v[i - sa]);
                }
            }
        });
        mirror_wall_fluxes<D>(f, a, b, 0, ncomp<D>);
        flux_difference<D>(f, r, a, g.h[a], 0, ncomp<D>, true);
    }
}

#define PMF_INSTANTIATE(D)                                                                                          \
    template void pressure_rhs<D>(const Grid<D>&, const MeshView<D>&, const MeshView<D>&, const MeshView<D>&,       \
                                  const Gas&, RhsScratch<D>&);                                                        \
    template void tvd_rhs<D>(const Grid<D>&, const MeshView<D>&, const MeshView<D>&, const MeshView<D>&, const Gas&, \
                             Limiter, const Boundaries<D>&, RhsScratch<D>&);                                        \
    template void acoustic_rhs<D>(const Grid<D>&, const MeshView<D>&, const MeshView<D>&, const MeshView<D>&,       \
                                  const Gas&, Limiter, const Boundaries<D>&, RhsScratch<D>&);                       \
    template void add_viscous<D>(const Grid<D>&, const MeshView<D>&, const MeshView<D>&, const Gas&,                 \
                                 const Boundaries<D>&, RhsScratch<D>&);                                             \
    template void mirror_wall_fluxes<D>(const MeshView<D>&, int, const Boundaries<D>&, int, int);                     \
    template void add_fourth_order_dissipation<D>(const Grid<D>&, const MeshView<D>&, const MeshView<D>&,             \
                                                  const MeshView<D>&, const Gas&, double, const MeshView<D>*,         \
                                                  const Boundaries<D>&, RhsScratch<D>&);
PMF_INSTANTIATE(1)
PMF_INSTANTIATE(2)
#undef PMF_INSTANTIATE

} // namespace pmf::drivers::gas
