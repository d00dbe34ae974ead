#include "drivers/gas/gas_transport.hpp"

#include "engine/error.hpp"
#include "kernels/remesh_split.hpp"

#include <algorithm>
#include <cmath>

namespace pmf::drivers::gas {

Sensor parse_sensor(std::string_view s) {
    if (s == "jameson") return Sensor::jameson;
    if (s == "ratio") return Sensor::ratio;
    fail("gas::parse_sensor", "unknown sensor '", s, "'; allowed: jameson, ratio");
}

RemeshKernel parse_remesh_kernel(std::string_view s) {
    if (s == "mp4") return RemeshKernel::mp4;
    if (s == "lambda2_limited" || s == "lambda2_tvd") return RemeshKernel::limited;
    if (s == "hybrid") return RemeshKernel::hybrid;
    fail("gas::parse_remesh_kernel", "unknown remeshing kernel '", s, "'; allowed: mp4, lambda2_limited, lambda2_tvd, hybrid");
}

namespace {

/// Source node and sign of line index i (possibly outside [0, n)) under the side rules.
inline int image(int i, int n, Rule lo, Rule hi, real& sign) {
    sign = 1;
    if (i < 0) {
        switch (lo) {
        case Rule::periodic: return ((i % n) + n) % n;
        case Rule::even: return -i;
        case Rule::odd: sign = -1; return -i;
        case Rule::copy: return 0;
        }
    } else if (i >= n) {
        switch (hi) {
        case Rule::periodic: return i % n;
        case Rule::even: return 2 * (n - 1) - i;
        case Rule::odd: sign = -1; return 2 * (n - 1) - i;
        case Rule::copy: return n - 1;
        }
    }
    return i;
}

/// Extended grid along `axis`: `pad` image nodes on each side, periodic (the wrap lands in images).
template <int D>
Grid<D> extended(const Grid<D>& g, int axis, int pad) {
    Grid<D> e = g;
    e.n[axis] += 2 * pad;
    e.lo[axis] -= pad * g.h[axis];
    e.periodic[axis] = true;
    return e;
}

} // namespace

template <int D>
Transport<D>::Transport(const Grid<D>& g, const Boundaries<D>& b, RemeshKernel k, std::string_view limited, Sensor sensor,
                        double threshold, double velocity_threshold, int width, double limiter_coupling, double gamma)
    : m_grid(g), m_bounds(b), m_rules(component_rules(b)), m_kernel(k), m_limited(limited), m_sensor(sensor),
      m_threshold(threshold),
      m_velocity_threshold(velocity_threshold), m_width(width), m_limiter_coupling(limiter_coupling), m_gamma(real(gamma)) {
    require(limited == "lambda2_tvd" || limited == "lambda2_limited", "gas::Transport", "limited kernel '", limited,
            "'; allowed: lambda2_tvd, lambda2_limited");
    m_disp.reset(g, 1, 0);
    m_chi.reset(g, 1, 0);
    m_chi.fill_zero();
    if (k == RemeshKernel::hybrid) m_tmp.reset(g, 1, 0);
    for (int a = 0; a < D; ++a) {
        const bool periodic = b.periodic(a);
        const int pad = periodic ? 0 : m_pad;
        require(periodic || g.n[a] > m_pad, "gas::Transport", "axis ", a, " has ", g.n[a], " nodes; walls and outflow need more than ",
                m_pad);
        const Grid<D> e = extended(g, a, pad);
        if (!periodic || k == RemeshKernel::hybrid) m_ext_disp[a].reset(e, 1, 0);
        if (!periodic && k == RemeshKernel::limited) m_ext_lim[a].reset(e, ncomp<D>, 0);
        if ((!periodic && k != RemeshKernel::limited) || k == RemeshKernel::hybrid) m_ext_mp4[a].reset(e, ncomp<D>, 0);
    }
}

template <int D>
void Transport<D>::update_sensor(const MeshView<D>& u, const MeshView<D>& w) {
    if (m_kernel != RemeshKernel::hybrid) return;
    auto raw = m_tmp.view();
    auto chi = m_chi.view();
    const real thr = real(m_threshold);
    const bool ratio = m_sensor == Sensor::ratio;
    constexpr real ratio_floor = real(0.002); // relative amplitude below which a bump is not a feature
    const int n0 = u.n[0], n1 = D == 1 ? 1 : u.n[D - 1];
    const real* fields[2] = {u.comp(c_rho), w.comp(D)};
    for_rows<D>(0, n1, [&](int j) {
        const std::ptrdiff_t o = row(u, j), od = row(raw, j);
        for (int i = 0; i < n0; ++i) {
            real psi = 0;
            for (const real* f : fields)
                for (int a = 0; a < D; ++a) {
                    const std::ptrdiff_t s = u.stride[a];
                    const real* x = f + o + i;
                    const real num = std::abs(x[s] - 2 * x[0] + x[-s]);
                    const real den = ratio ? std::abs(x[s] - x[0]) + std::abs(x[0] - x[-s]) + ratio_floor * std::abs(x[0])
                                           : x[s] + 2 * x[0] + x[-s];
                    psi = std::max(psi, num / den);
                }
            // compressions / expansions the ρ and p sensors miss (u jumps with uniform ρ, p):
            // the jump of the normal velocity over two cells against the sound speed
            bool fast = false;
            if (m_velocity_threshold > 0) {
                const real c = std::sqrt(m_gamma * std::max(w.comp(D + 1)[o + i], real(0)));
                for (int a = 0; a < D; ++a) {
                    const std::ptrdiff_t s = u.stride[a];
                    const real* v = w.comp(a) + o + i;
                    fast = fast || std::abs(v[s] - v[-s]) > real(2 * m_velocity_threshold) * c;
                }
            }
            raw.comp(0)[od + i] = psi > thr || fast ? real(1) : real(0);
        }
    });
    // dilation by m_width nodes: along x into chi, then along y back through raw
    const int wd = m_width;
    for_rows<D>(0, n1, [&](int j) {
        const real* r = raw.comp(0) + row(raw, j);
        real* c = chi.comp(0) + row(chi, j);
        for (int i = 0; i < n0; ++i) {
            real m = 0;
            for (int k = std::max(0, i - wd); k <= std::min(n0 - 1, i + wd); ++k) m = std::max(m, r[k]);
            c[i] = m;
        }
    });
    if constexpr (D == 2) {
        for_rows<D>(0, n1, [&](int j) {
            real* r = raw.comp(0) + row(raw, j);
            for (int i = 0; i < n0; ++i) {
                real m = 0;
                for (int k = std::max(0, j - wd); k <= std::min(n1 - 1, j + wd); ++k) m = std::max(m, chi.comp(0)[i + row(chi, k)]);
                r[i] = m;
            }
        });
        for_rows<D>(0, n1, [&](int j) {
            std::copy(raw.comp(0) + row(raw, j), raw.comp(0) + row(raw, j) + n0, chi.comp(0) + row(chi, j));
        });
    }
    double count = 0;
    for (int j = 0; j < n1; ++j)
        for (int i = 0; i < n0; ++i) count += chi.comp(0)[i + row(chi, j)];
    m_flagged = count / (double(n0) * n1);
}

template <int D>
void Transport<D>::to_extended(const MeshView<D>& q, int comps, const AxisRules<D>* rules, MeshField<D>& ext, int axis,
                               const MeshView<D>* weight, bool complement) {
    auto e = ext.view();
    const int n = q.n[axis];
    const int pad = (e.n[axis] - n) / 2;
    const int n0 = q.n[0];
    auto wgt = [&](std::ptrdiff_t o) -> real {
        if (!weight) return real(1);
        const real c = weight->comp(0)[o];
        return complement ? real(1) - c : c;
    };
    if (axis == 0) {
        const int n1 = D == 1 ? 1 : q.n[D - 1];
        for_rows<D>(0, n1, [&](int j) {
            const std::ptrdiff_t oq = row(q, j), oe = row(e, j);
            const std::ptrdiff_t ow = weight ? row(*weight, j) : 0;
            for (int c = 0; c < comps; ++c) {
                const Rule lo = rules[c][axis][0], hi = rules[c][axis][1];
                const real* src = q.comp(c);
                real* dst = e.comp(c);
                for (int m = 0; m < n + 2 * pad; ++m) {
                    real sign;
                    const int i = image(m - pad, n, lo, hi, sign);
                    dst[oe + m] = sign * src[oq + i] * wgt(ow + i);
                }
            }
        });
    } else if constexpr (D == 2) {
        for_rows<D>(0, n + 2 * pad, [&](int m) {
            for (int c = 0; c < comps; ++c) {
                real sign;
                const int jj = image(m - pad, n, rules[c][axis][0], rules[c][axis][1], sign);
                const real* src = q.comp(c);
                real* dst = e.comp(c);
                const std::ptrdiff_t oq = row(q, jj), oe = row(e, m);
                const std::ptrdiff_t ow = weight ? row(*weight, jj) : 0;
                if (weight)
                    for (int i = 0; i < n0; ++i) dst[oe + i] = sign * src[oq + i] * wgt(ow + i);
                else
                    for (int i = 0; i < n0; ++i) dst[oe + i] = sign * src[oq + i];
            }
        });
    }
}

template <int D>
void Transport<D>::run(std::string_view stencil, MeshField<D>& q, int axis, const MeshView<D>& disp) {
    kernels::SweepArgs<D> a;
    a.q = q.view();
    a.ncomp = ncomp<D>;
    a.axis = axis;
    a.disp = disp;
    for (int c = 0; c < ncomp<D>; ++c) a.rules[c] = {Ghost::periodic, Ghost::periodic};
    a.limiter_coupling = stencil == m_limited ? m_limiter_coupling : 0.0;
    kernels::remesh_sweep(stencil, a);
}

template <int D>
void Transport<D>::sweep(const MeshView<D>& u, int axis, double tau) {
    // displacements in cells: δ = τ m_a / (ρ h_a)
    auto dv = m_disp.view();
    const int n0 = u.n[0], n1 = D == 1 ? 1 : u.n[D - 1];
    const real scale = real(tau / m_grid.h[axis]);
    double dmax = 0;
#pragma omp parallel for schedule(static) reduction(max : dmax) if (n1 >= parallel_rows)
    for (int j = 0; j < n1; ++j) {
        const std::ptrdiff_t o = row(u, j), od = row(dv, j);
        const real* rho = u.comp(c_rho) + o;
        const real* m = u.comp(c_mom(axis)) + o;
        real* d = dv.comp(0) + od;
        for (int i = 0; i < n0; ++i) {
            d[i] = scale * m[i] / rho[i];
            dmax = std::max(dmax, double(std::abs(d[i])));
        }
    }
    m_last_dmax = dmax;
    require(std::isfinite(dmax) && dmax <= m_pad - 6, "gas::Transport::sweep", "a particle moves ", dmax,
            " cells along axis ", axis, " in one sweep (at most ", m_pad - 6, "): lower time.cfl");

    const bool periodic = m_bounds.periodic(axis);
    const bool hybrid = m_kernel == RemeshKernel::hybrid && m_flagged > 0;
    const RemeshKernel k = m_kernel == RemeshKernel::hybrid ? (m_flagged > 0 ? RemeshKernel::hybrid : RemeshKernel::mp4)
                                                             : m_kernel;
    const std::string_view name = k == RemeshKernel::limited ? m_limited : std::string_view("mp4");
    if (periodic && !hybrid) {
        kernels::SweepArgs<D> a;
        a.q = u;
        a.ncomp = ncomp<D>;
        a.axis = axis;
        a.disp = dv;
        for (int c = 0; c < ncomp<D>; ++c) a.rules[c] = {Ghost::periodic, Ghost::periodic};
        kernels::remesh_sweep(name, a);
        return;
    }
    // displacement images: the normal velocity's rule
    AxisRules<D> drule[1];
    drule[0] = m_rules[c_mom(axis)];
    auto dview = m_disp.view();
    to_extended(dview, 1, drule, m_ext_disp[axis], axis, nullptr, false);
    const MeshView<D> edisp = m_ext_disp[axis].view();
    if (k == RemeshKernel::hybrid) {
        // M'4 on every line (tuned sweep), the limited kernel on the flagged segments only, packed
        // with margins into a compact mesh of independent lines
        MeshField<D>& e = m_ext_mp4[axis];
        to_extended(u, ncomp<D>, m_rules.data(), e, axis, nullptr, false);
        build_windows(u, axis, 6 + int(std::ceil(dmax)));
        pack_windows(axis);
        run("mp4", e, axis, edisp);
        if (!m_windows.empty()) {
            // the limited kernel, and M3 (positive weights shared by every component) as the
            // fallback of segments where the limited result loses positivity
            MeshField<2>& m3 = m_compact_m3[axis];
            if (m3.ncomp() == 0 || m3.grid().n[1] != m_compact[axis].grid().n[1]) m3.reset(m_compact[axis].grid(), ncomp<D>, 0);
            for (int c = 0; c < ncomp<D>; ++c)
                std::copy(m_compact[axis].view().comp(c), m_compact[axis].view().comp(c) + std::ptrdiff_t(m_compact_rows) * m3.view().stride[1],
                          m3.view().comp(c));
            for (MeshField<2>* f : {&m_compact[axis], &m3}) {
                kernels::SweepArgs<2> a;
                a.q = f->view();
                a.q.n[1] = m_compact_rows; // the rows in use
                a.ncomp = ncomp<D>;
                a.axis = 0;
                a.disp = m_compact_disp[axis].view();
                a.disp.n[1] = m_compact_rows;
                for (int c = 0; c < ncomp<D>; ++c) a.rules[c] = {Ghost::periodic, Ghost::periodic};
                kernels::remesh_sweep(f == &m3 ? std::string_view("m3") : m_limited, a);
            }
        }
        blend(u, axis);
    } else {
        MeshField<D>& e = k == RemeshKernel::limited ? m_ext_lim[axis] : m_ext_mp4[axis];
        to_extended(u, ncomp<D>, m_rules.data(), e, axis, nullptr, false);
        run(name, e, axis, edisp);
        // back onto the grid (the interior of the extended lines)
        auto a = e.view();
        const int pad = (a.n[axis] - u.n[axis]) / 2;
        for (int c = 0; c < ncomp<D>; ++c) {
            const real* pa = a.comp(c);
            real* dst = u.comp(c);
            for_rows<D>(0, n1, [&](int j) {
                const std::ptrdiff_t oq = row(u, j);
                const std::ptrdiff_t oe = axis == 0 ? row(a, j) + pad : row(a, j + pad);
                for (int i = 0; i < n0; ++i) dst[oq + i] = pa[oe + i];
            });
        }
    }
    zero_wall_components<D>(u, m_bounds);
}

/// Offsets of the first node of line l along `axis` in a view, lines enumerated over the other axes.
template <int D>
std::ptrdiff_t line_offset(const MeshView<D>& v, int axis, std::ptrdiff_t l) {
    if constexpr (D == 1) {
        (void)axis, (void)l;
        return 0;
    } else {
        return axis == 0 ? row(v, int(l)) : std::ptrdiff_t(l);
    }
}

template <int D>
void Transport<D>::build_windows(const MeshView<D>& u, int axis, int margin) {
    // Flagged segments of every line (the walk starts on an unflagged node so that periodic
    // segments never wrap), each widened by `margin` nodes — the reach of the limiter's slopes
    // plus the displacement — into a window, windows that touch merged.
    auto chi = m_chi.view();
    const int n = u.n[axis];
    const bool periodic = m_bounds.periodic(axis);
    const int pad = periodic ? 0 : m_pad;
    const std::ptrdiff_t lines = std::ptrdiff_t(u.interior_nodes() / std::size_t(n));
    const std::ptrdiff_t sc = chi.stride[axis];
    m_windows.clear();
    m_segments.clear();
    m_line_windows.assign(std::size_t(lines) + 1, 0);
    m_line_segments.assign(std::size_t(lines) + 1, 0);
    const int width = n + 2 * pad; // compact rows hold one extended line
    int row_count = 0, cursor = width;
    for (std::ptrdiff_t l = 0; l < lines; ++l) {
        m_line_windows[l] = int(m_windows.size());
        m_line_segments[l] = int(m_segments.size());
        const real* x = chi.comp(0) + line_offset(chi, axis, l);
        int flagged = 0, start = 0;
        for (int i = 0; i < n; ++i) flagged += x[i * sc] > 0;
        if (flagged == 0) continue;
        if (periodic && flagged < n)
            while (x[start * sc] > 0) ++start;
        int k = 0;
        while (k < n) {
            const int i0 = start + k;
            if (!(x[(i0 % n) * sc] > 0)) {
                ++k;
                continue;
            }
            int len = 0;
            while (k + len < n && x[((start + k + len) % n) * sc] > 0) ++len;
            m_segments.push_back({i0, len});
            int lo = i0 - margin, hi = i0 + len + margin; // [lo, hi) in line coordinates
            if (!periodic) lo = std::max(lo, -pad), hi = std::min(hi, n + pad);
            if (periodic && flagged == n) lo = 0, hi = n;
            if (m_windows.size() > std::size_t(m_line_windows[l]) && lo <= m_windows.back().hi) {
                Window& w = m_windows.back(); // merge with the previous window of this line
                if (w.col + (hi - w.lo) <= width) {
                    cursor += hi - w.hi;
                    w.hi = hi;
                    k += len;
                    continue;
                }
            }
            if (cursor + (hi - lo) > width) ++row_count, cursor = 0;
            m_windows.push_back({l, lo, hi, row_count - 1, cursor});
            cursor += hi - lo;
            k += len;
        }
    }
    m_line_windows[lines] = int(m_windows.size());
    m_line_segments[lines] = int(m_segments.size());
    if (row_count == 0) return;
    MeshField<2>& cq = m_compact[axis];
    if (cq.ncomp() == 0 || cq.grid().n[1] < row_count) { // grows by a quarter when it must grow
        const Grid<2> cg = Grid<2>::make({width, row_count + row_count / 4 + 2}, {0.0, 0.0}, {1.0, 1.0}, {true, true});
        cq.reset(cg, ncomp<D>, 0);
        m_compact_disp[axis].reset(cg, 1, 0);
    }
    m_compact_rows = row_count;
}

template <int D>
void Transport<D>::pack_windows(int axis) {
    // Copy the extended lines' data and displacements into the compact rows (zeros elsewhere).
    auto e = m_ext_mp4[axis].view(), ed = m_ext_disp[axis].view();
    auto c = m_compact[axis].view(), cd = m_compact_disp[axis].view();
    // only the rows in use, and only their interior (the compact mesh has no ghosts)
    for (int q = 0; q < ncomp<D>; ++q) std::fill(c.comp(q), c.comp(q) + std::ptrdiff_t(m_compact_rows) * c.stride[1], real(0));
    std::fill(cd.comp(0), cd.comp(0) + std::ptrdiff_t(m_compact_rows) * cd.stride[1], real(0));
    const int N = e.n[axis];
    const int pad = m_bounds.periodic(axis) ? 0 : m_pad;
    const std::ptrdiff_t se = e.stride[axis], sd = ed.stride[axis];
    const std::ptrdiff_t nw = std::ptrdiff_t(m_windows.size());
#pragma omp parallel for schedule(dynamic, 16) if (nw >= 4 * parallel_rows)
    for (std::ptrdiff_t k = 0; k < nw; ++k) {
        const Window& w = m_windows[k];
        const std::ptrdiff_t oe = line_offset(e, axis, w.line), od = line_offset(ed, axis, w.line);
        const std::ptrdiff_t oc = row(c, w.row) + w.col, ocd = row(cd, w.row) + w.col;
        for (int i = w.lo; i < w.hi; ++i) {
            const int m = ((i + pad) % N + N) % N; // extended-line index (periodic lines wrap)
            for (int q = 0; q < ncomp<D>; ++q) c.comp(q)[oc + i - w.lo] = e.comp(q)[oe + m * se];
            cd.comp(0)[ocd + i - w.lo] = ed.comp(0)[od + m * sd];
        }
    }
}

template <int D>
void Transport<D>::blend(const MeshView<D>& u, int axis) {
    // Per line: flagged segments take the limited result, the rest the M'4 one; each segment's
    // mass mismatch Σ_S w_i (L_i − M_i) (trapezoid weights w) — the difference of the two kernels'
    // fluxes through the segment's ends, small where the ends sit in quiet flow — is taken back
    // from the segment's nodes in proportion to |L_i − M_i| (never more than |L_i − M_i| at a node,
    // and nothing where the kernels agree), so Σ w q is exactly what M'4 gives: conserved.
    const auto M = m_ext_mp4[axis].view();  // MeshView<D>
    auto C = m_compact[axis].view(), C3 = m_compact_m3[axis].view();  // MeshView<2>: lines of windows
    const int n = u.n[axis];
    const bool periodic = m_bounds.periodic(axis);
    const int pad = periodic ? 0 : m_pad;
    const std::ptrdiff_t su = u.stride[axis], se = M.stride[axis];
    const std::ptrdiff_t lines = std::ptrdiff_t(u.interior_nodes() / std::size_t(n));
    auto weight = [&](int i) { return !periodic && (i == 0 || i == n - 1) ? 0.5 : 1.0; };
    long fallbacks = 0;
#pragma omp parallel for schedule(static) reduction(+ : fallbacks) if (lines >= parallel_rows)
    for (std::ptrdiff_t l = 0; l < lines; ++l) {
        const std::ptrdiff_t ou = line_offset(u, axis, l), om = line_offset(M, axis, l) + pad * se;
        for (int c = 0; c < ncomp<D>; ++c) {
            const real* mc = M.comp(c) + om;
            real* q = u.comp(c) + ou;
            for (int i = 0; i < n; ++i) q[i * su] = mc[i * se];
        }
        int w = m_line_windows[l];
        for (int sgi = m_line_segments[l]; sgi < m_line_segments[l + 1]; ++sgi) {
            const Segment sg = m_segments[sgi];
            while (m_windows[w].hi < sg.start + sg.len) ++w; // the window holding this segment
            const Window& win = m_windows[w];
            // the limited result, unless it has a node with ρ ≤ 0 or p ≤ 0: then M3
            const MeshView<2>* src = &C;
            for (int k = 0; k < sg.len && src == &C; ++k) {
                const int i = sg.start + k;
                const std::ptrdiff_t o = row(C, win.row) + win.col + (i - win.lo);
                const double rho = C.comp(c_rho)[o];
                double kin = 0;
                for (int d = 0; d < D; ++d) kin += double(C.comp(c_mom(d))[o]) * C.comp(c_mom(d))[o];
                if (!(rho > 0) || !(C.comp(c_energy<D>)[o] - 0.5 * kin / rho > 0)) src = &C3;
            }
            if (src == &C3) ++fallbacks;
            for (int c = 0; c < ncomp<D>; ++c) {
                const real* base = src->comp(c) + row(*src, win.row) + win.col - win.lo;
                const real* mc = M.comp(c) + om;
                real* q = u.comp(c) + ou;
                double mismatch = 0, spread = 0;
                for (int k = 0; k < sg.len; ++k) {
                    const int i = sg.start + k, ii = i % n;
                    const double d = double(base[i]) - mc[ii * se];
                    q[ii * su] = base[i];
                    mismatch += weight(ii) * d;
                    spread += weight(ii) * std::abs(d);
                }
                if (spread > 0)
                    for (int k = 0; k < sg.len; ++k) {
                        const int i = sg.start + k, ii = i % n;
                        q[ii * su] -= real(mismatch * std::abs(double(base[i]) - mc[ii * se]) / spread);
                    }
            }
        }
    }
    m_fallbacks += fallbacks;
}

template class Transport<1>;
template class Transport<2>;

} // namespace pmf::drivers::gas
