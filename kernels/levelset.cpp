#include "kernels/levelset.hpp"

#include "engine/error.hpp"
#include "kernels/operators.hpp"
#include "kernels/particle_mesh.hpp"
#include "kernels/stencil_dispatch.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <limits>

namespace pmf::kernels {

// ------------------------------------------------------------------------------------ curvature

template <int D>
void curvature(const Grid<D>& g, const MeshView<D>& phi, int c, const MeshView<D>& out, int co, int order, double kappa_max,
               double band) {
    require(order == 2 || order == 4, "curvature", "order ", order, " (allowed 2, 4)");
    require(phi.ghost >= order / 2, "curvature", "order ", order, " needs ", order / 2, " ghost layers, φ has ", phi.ghost);
    const int r = order / 2;
    // first- and second-derivative stencils over offsets −r..r (unit spacing)
    const double c1[2][5] = {{-0.5, 0, 0.5, 0, 0}, {1.0 / 12, -8.0 / 12, 0, 8.0 / 12, -1.0 / 12}};
    const double c2[2][5] = {{1, -2, 1, 0, 0}, {-1.0 / 12, 16.0 / 12, -30.0 / 12, 16.0 / 12, -1.0 / 12}};
    const double* d1 = c1[order / 4];
    const double* d2 = c2[order / 4];
    for_each_row<D>(g.n, [&](const Index<D>& row) {
        const real* p = phi.comp(c) + phi.offset(row);
        real* o = out.comp(co) + out.offset(row);
        for (int i = 0; i < g.n[0]; ++i) {
            const real* q = p + i;
            if (!(std::abs(double(q[0])) < band)) {
                o[i] = 0;
                continue;
            }
            double gr[3] = {0, 0, 0}, H[3][3] = {};
            for (int a = 0; a < D; ++a) {
                const std::ptrdiff_t s = phi.stride[a];
                double ga = 0, haa = 0;
                for (int k = -r; k <= r; ++k) {
                    ga += d1[k + r] * q[k * s];
                    haa += d2[k + r] * q[k * s];
                }
                gr[a] = ga / g.h[a];
                H[a][a] = haa / (g.h[a] * g.h[a]);
                for (int b = 0; b < a; ++b) {
                    const std::ptrdiff_t t = phi.stride[b];
                    double hab = 0;
                    for (int k = -r; k <= r; ++k) {
                        if (d1[k + r] == 0) continue;
                        for (int l = -r; l <= r; ++l) hab += d1[k + r] * d1[l + r] * q[k * s + l * t];
                    }
                    H[a][b] = H[b][a] = hab / (g.h[a] * g.h[b]);
                }
            }
            double n2 = 0, lap = 0, hess = 0;
            for (int a = 0; a < D; ++a) {
                n2 += gr[a] * gr[a];
                lap += H[a][a];
                for (int b = 0; b < D; ++b) hess += gr[a] * H[a][b] * gr[b];
            }
            double k = 0;
            if (n2 > 1e-24) k = (n2 * lap - hess) / (n2 * std::sqrt(n2));
            o[i] = real(std::clamp(k, -kappa_max, kappa_max));
        }
    });
}

// ------------------------------------------------------------------------------------ interpolation

namespace {

/// d²w_k/dy² of a polynomial stencil (coefficients highest degree first).
template <class S>
void second_derivative_weights(double y, double* w) {
    constexpr int deg = S::degree;
    for (int k = 0; k < S::support; ++k) {
        double acc = 0;
        for (int p = 0; p + 2 <= deg; ++p) acc = acc * y + double(deg - p) * (deg - p - 1) * S::coefficients[k][p];
        w[k] = acc / S::denominator;
    }
}

/// φ, and optionally ∇φ and the Hessian (row-major D×D), of the stencil interpolant at x.
template <class S, int D>
double sample(const Grid<D>& g, const MeshView<D>& v, int c, const std::array<double, D>& x, std::array<double, D>* grad,
              std::array<double, D * D>* hess = nullptr) {
    constexpr int W = S::support;
    std::array<int, D> j0;
    std::array<std::array<double, W>, D> w, dw, d2w;
    for (int d = 0; d < D; ++d) {
        const double t = (x[d] - g.lo[d]) / g.h[d];
        const int j = int(std::floor(t + cell_offset<S>));
        const double y = t - j;
        S::weights(y, w[d].data());
        if (grad || hess) S::derivative_weights(y, dw[d].data());
        if (hess) second_derivative_weights<S>(y, d2w[d].data());
        j0[d] = j - S::shift;
    }
    const real* base = v.comp(c);
    double val = 0;
    std::array<double, D> gs{};
    std::array<double, D * D> hs{};
    if constexpr (D == 2) {
        // separable: per stencil row the x-sums of f with w, w′, w″, then the y-weights
        // (mathematically the same sums as below, in another order; ~5× fewer operations; the
        // redistancing's Newton calls this)
        for (int ky = 0; ky < W; ++ky) {
            const real* f = base + std::ptrdiff_t(j0[1] + ky) * v.stride[1] + std::ptrdiff_t(j0[0]) * v.stride[0];
            double r0 = 0, r1 = 0, r2 = 0;
            for (int kx = 0; kx < W; ++kx) {
                const double fk = f[std::ptrdiff_t(kx) * v.stride[0]];
                r0 += w[0][kx] * fk;
                if (grad || hess) r1 += dw[0][kx] * fk;
                if (hess) r2 += d2w[0][kx] * fk;
            }
            val += w[1][ky] * r0;
            if (grad || hess) gs[0] += w[1][ky] * r1, gs[1] += dw[1][ky] * r0;
            if (hess) hs[0] += w[1][ky] * r2, hs[2] += dw[1][ky] * r1, hs[3] += d2w[1][ky] * r0;
        }
    } else {
        // weight of axis d for derivative order o (0, 1, 2) at stencil point k
        auto wt = [&](int d, int o, int k) { return o == 0 ? w[d][k] : o == 1 ? dw[d][k] : d2w[d][k]; };
        std::array<int, D> k{};
        for (;;) {
            std::ptrdiff_t off = 0;
            for (int d = 0; d < D; ++d) off += std::ptrdiff_t(j0[d] + k[d]) * v.stride[d];
            const double f = base[off];
            double w0 = 1;
            for (int d = 0; d < D; ++d) w0 *= w[d][k[d]];
            val += w0 * f;
            if (grad || hess)
                for (int a = 0; a < D; ++a) {
                    double wa = 1;
                    for (int d = 0; d < D; ++d) wa *= wt(d, d == a ? 1 : 0, k[d]);
                    gs[a] += wa * f;
                    if (hess)
                        for (int b = 0; b <= a; ++b) {
                            double wb = 1;
                            for (int d = 0; d < D; ++d) wb *= wt(d, (d == a) + (d == b), k[d]);
                            hs[a * D + b] += wb * f;
                        }
                }
            int d = 0;
            for (; d < D; ++d) {
                if (++k[d] < W) break;
                k[d] = 0;
            }
            if (d == D) break;
        }
    }
    if (grad)
        for (int d = 0; d < D; ++d) (*grad)[d] = gs[d] / g.h[d];
    if (hess)
        for (int a = 0; a < D; ++a)
            for (int b = 0; b <= a; ++b) (*hess)[a * D + b] = (*hess)[b * D + a] = hs[a * D + b] / (g.h[a] * g.h[b]);
    return val;
}

/// Solves the n×n system M z = r in place (Gaussian elimination, partial pivoting); false if singular.
template <int N>
bool solve_small(std::array<double, N * N>& M, std::array<double, N>& r) {
    for (int c = 0; c < N; ++c) {
        int p = c;
        for (int q = c + 1; q < N; ++q)
            if (std::abs(M[q * N + c]) > std::abs(M[p * N + c])) p = q;
        if (!(std::abs(M[p * N + c]) > 1e-300)) return false;
        if (p != c) {
            for (int q = 0; q < N; ++q) std::swap(M[c * N + q], M[p * N + q]);
            std::swap(r[c], r[p]);
        }
        for (int q = c + 1; q < N; ++q) {
            const double f = M[q * N + c] / M[c * N + c];
            for (int e = c; e < N; ++e) M[q * N + e] -= f * M[c * N + e];
            r[q] -= f * r[c];
        }
    }
    for (int c = N - 1; c >= 0; --c) {
        for (int e = c + 1; e < N; ++e) r[c] -= M[c * N + e] * r[e];
        r[c] /= M[c * N + c];
    }
    return true;
}

/// The evaluation point of y: wrapped on periodic axes, clamped into the box on the others.
template <int D>
std::array<double, D> evaluation_point(const Grid<D>& g, std::array<double, D> y) {
    for (int d = 0; d < D; ++d) {
        if (!std::isfinite(y[d])) y[d] = g.lo[d];
        if (g.periodic[d]) {
            const double L = g.length(d);
            y[d] -= L * std::floor((y[d] - g.lo[d]) / L);
            if (y[d] >= g.lo[d] + L) y[d] -= L;
        } else {
            y[d] = std::isfinite(y[d]) ? std::clamp(y[d], g.lo[d], g.hi(d)) : g.lo[d];
        }
    }
    return y;
}

/// The interpolant continued across walls as the even image of φ (the ghost rule of the level
/// set): y is reflected into the box and the derivatives across the wall change sign.
template <class S, int D>
double sample_extended(const Grid<D>& g, const MeshView<D>& v, int c, std::array<double, D> y, std::array<double, D>& grad,
                       std::array<double, D * D>& hess) {
    std::array<double, D> sgn;
    sgn.fill(1.0);
    for (int d = 0; d < D; ++d) {
        if (g.periodic[d] || !std::isfinite(y[d])) continue;
        if (y[d] < g.lo[d]) y[d] = 2 * g.lo[d] - y[d], sgn[d] = -1;
        else if (y[d] > g.hi(d)) y[d] = 2 * g.hi(d) - y[d], sgn[d] = -1;
    }
    const double v0 = sample<S, D>(g, v, c, evaluation_point<D>(g, y), &grad, &hess);
    for (int a = 0; a < D; ++a) {
        grad[a] *= sgn[a];
        for (int b = 0; b < D; ++b) hess[a * D + b] *= sgn[a] * sgn[b];
    }
    return v0;
}

} // namespace

template <int D>
double interpolate(std::string_view stencil, const Grid<D>& g, const MeshView<D>& phi, int c,
                   const std::type_identity_t<std::array<double, D>>& x, std::array<double, D>* gradient) {
    const int need = mesh_ghost_layers(stencil, "interpolate");
    require(phi.ghost >= need, "interpolate", "stencil '", stencil, "' needs ", need, " ghost layers, φ has ", phi.ghost);
    return dispatch_stencil(stencil, [&]<class S>() { return sample<S, D>(g, phi, c, evaluation_point<D>(g, x), gradient); },
                            "interpolate");
}

template <int D>
void extend_along_normals(std::string_view stencil, const Grid<D>& g, const MeshView<D>& phi, int c, const MeshView<D>& f,
                          int cf, double band, const MeshView<D>& out, int co) {
    const int need = mesh_ghost_layers(stencil, "extend_along_normals");
    require(phi.ghost >= need && f.ghost >= need, "extend_along_normals", "stencil '", stencil, "' needs ", need,
            " ghost layers, φ has ", phi.ghost, ", f has ", f.ghost);
    require(out.data != f.data || co != cf, "extend_along_normals", "out must not alias f");
    dispatch_stencil(
        stencil,
        [&]<class S>() {
            for_each_row<D>(g.n, [&](const Index<D>& r) {
                Index<D> i = r;
                real* o = out.comp(co) + out.offset(r);
                for (i[0] = 0; i[0] < g.n[0]; ++i[0]) {
                    const double p = phi.at(c, i);
                    double val = f.at(cf, i);
                    if (std::abs(p) < band) {
                        std::array<double, D> x, gr;
                        for (int d = 0; d < D; ++d) x[d] = g.x(d, i[d]);
                        sample<S, D>(g, phi, c, x, &gr);
                        double gn2 = 0;
                        for (int d = 0; d < D; ++d) gn2 += gr[d] * gr[d];
                        if (gn2 > 1e-12) {
                            for (int d = 0; d < D; ++d) x[d] -= p * gr[d] / gn2;
                            val = sample<S, D>(g, f, cf, evaluation_point<D>(g, x), nullptr);
                        }
                    }
                    o[i[0]] = real(val);
                }
            });
        },
        "extend_along_normals");
}

// ------------------------------------------------------------------------------------ redistancing

namespace {

/// Linear node index (x fastest).
template <int D>
std::size_t linear(const Grid<D>& g, const Index<D>& i) {
    std::size_t k = 0, s = 1;
    for (int d = 0; d < D; ++d) k += std::size_t(i[d]) * s, s *= std::size_t(g.n[d]);
    return k;
}
template <int D>
Index<D> unlinear(const Grid<D>& g, std::size_t k) {
    Index<D> i;
    for (int d = 0; d < D; ++d) i[d] = int(k % std::size_t(g.n[d])), k /= std::size_t(g.n[d]);
    return i;
}

/// Cut cells (a sign change of φ among the corners: the zero level crosses them), their centres
/// as seeds, and for every node within `reach` of one the nearest seed (label-correcting BFS over
/// the 3^D − 1 neighbours, Euclidean distance to the seed): the start of the closest-point Newton
/// and the test that a converged point is a genuine interface point.
template <int D>
struct CutCells {
    std::vector<int> seed_of;         ///< per cell (indexed by its lowest corner node): its seed, or −1 if not cut
    std::vector<std::array<double, D>> seed;
    std::vector<int> nearest;         ///< per node: seed index or −1
    std::vector<double> d2;           ///< per node: squared distance to that seed

    CutCells(const Grid<D>& g, const MeshView<D>& phi, int c, double reach) {
        const std::size_t N = g.nodes();
        seed_of.assign(N, -1);
        nearest.assign(N, -1);
        d2.assign(N, 1e300);
        std::deque<std::size_t> queue;
        for (std::size_t k = 0; k < N; ++k) {
            const Index<D> i = unlinear<D>(g, k);
            bool inside_box = true;
            for (int d = 0; d < D; ++d) inside_box = inside_box && (g.periodic[d] || i[d] < g.n[d] - 1);
            if (!inside_box) continue;
            bool neg = false, pos = false;
            std::array<double, D> centre;
            for (int d = 0; d < D; ++d) centre[d] = g.x(d, i[d]) + 0.5 * g.h[d];
            for (int m = 0; m < (1 << D); ++m) {
                Index<D> j = i;
                for (int d = 0; d < D; ++d)
                    if (m >> d & 1) j[d] = (j[d] + 1) % g.n[d];
                const double v = phi.at(c, j);
                neg = neg || v <= 0, pos = pos || v > 0;
            }
            if (!(neg && pos)) continue;
            const int id = int(seed.size());
            seed_of[k] = id;
            seed.push_back(centre);
            for (int m = 0; m < (1 << D); ++m) {
                Index<D> j = i;
                for (int d = 0; d < D; ++d)
                    if (m >> d & 1) j[d] = (j[d] + 1) % g.n[d];
                const std::size_t q = linear<D>(g, j);
                const double e = dist2(g, j, centre);
                if (e < d2[q]) {
                    if (nearest[q] < 0) queue.push_back(q);
                    d2[q] = e, nearest[q] = id;
                }
            }
        }
        const double r2 = reach * reach;
        while (!queue.empty()) {
            const std::size_t q = queue.front();
            queue.pop_front();
            const Index<D> i = unlinear<D>(g, q);
            const auto& sc = seed[std::size_t(nearest[q])];
            for (int m = 0; m < ipow3(); ++m) {
                Index<D> j = i;
                int mm = m;
                bool ok = true, self = true;
                for (int d = 0; d < D; ++d) {
                    const int off = mm % 3 - 1;
                    mm /= 3;
                    self = self && off == 0;
                    j[d] += off;
                    if (j[d] < 0 || j[d] >= g.n[d]) {
                        if (!g.periodic[d]) ok = false;
                        else j[d] = (j[d] + g.n[d]) % g.n[d];
                    }
                }
                if (!ok || self) continue;
                const double e = dist2(g, j, sc);
                const std::size_t t = linear<D>(g, j);
                if (e < d2[t] && e < r2) {
                    const bool fresh = nearest[t] < 0;
                    d2[t] = e, nearest[t] = nearest[q];
                    (void)fresh;
                    queue.push_back(t);
                }
            }
        }
    }
    static constexpr int ipow3() { return D == 1 ? 3 : D == 2 ? 9 : 27; }
    bool is_cut(std::size_t cell) const { return seed_of[cell] >= 0; }
    /// Squared distance from node j to point y (minimal image on periodic axes).
    static double dist2(const Grid<D>& g, const Index<D>& j, const std::array<double, D>& y) {
        double e = 0;
        for (int d = 0; d < D; ++d) {
            double dx = g.x(d, j[d]) - y[d];
            if (g.periodic[d]) dx -= g.length(d) * std::round(dx / g.length(d));
            e += dx * dx;
        }
        return e;
    }
    /// The cell holding y (periodic axes wrapped; others may be −1 or n − 1 just outside).
    Index<D> cell_of(const Grid<D>& g, const std::array<double, D>& y) const {
        Index<D> base;
        for (int d = 0; d < D; ++d) {
            double t = (y[d] - g.lo[d]) / g.h[d];
            if (g.periodic[d]) t -= g.cells(d) * std::floor(t / g.cells(d));
            base[d] = int(std::floor(t));
        }
        return base;
    }
    /// f(seed) for every cut cell of the 3^D block around cell `base`, until f returns true.
    template <class F>
    bool any_cut_around(const Grid<D>& g, const Index<D>& base, F&& f) const {
        for (int m = 0; m < ipow3(); ++m) {
            Index<D> j = base;
            int mm = m;
            bool ok = true;
            for (int d = 0; d < D; ++d) {
                j[d] += mm % 3 - 1;
                mm /= 3;
                if (g.periodic[d]) j[d] = (j[d] + g.n[d]) % g.n[d];
                else if (j[d] < 0 || j[d] >= g.n[d] - 1) ok = false;
            }
            if (ok && is_cut(linear<D>(g, j)) && f(seed_of[linear<D>(g, j)])) return true;
        }
        return false;
    }
    /// True when y lies in a cut cell or one of its neighbours (the zero level of the
    /// interpolant there is a genuine crossing of the nodal φ, not an oscillation of it).
    bool near_cut(const Grid<D>& g, std::array<double, D> y) const {
        return any_cut_around(g, cell_of(g, y), [](int) { return true; });
    }
    /// Σ over the corners of the cut cell of seed s of ±φ per axis (+ on the upper face): the
    /// direction of ∇φ across the cell, up to a positive factor.
    std::array<double, D> corner_gradient(const Grid<D>& g, const MeshView<D>& phi, int c, int s) const {
        Index<D> base;
        for (int d = 0; d < D; ++d) base[d] = int(std::floor((seed[std::size_t(s)][d] - g.lo[d]) / g.h[d]));
        std::array<double, D> gr{};
        for (int m = 0; m < (1 << D); ++m) {
            Index<D> j = base;
            for (int d = 0; d < D; ++d)
                if (m >> d & 1) j[d] = g.periodic[d] ? (j[d] + 1) % g.n[d] : j[d] + 1;
            const double v = phi.at(c, j);
            for (int d = 0; d < D; ++d) gr[d] += (m >> d & 1) ? v / g.h[d] : -v / g.h[d];
        }
        return gr;
    }
    /// The seed of the cut cell holding y, else of the cut cell among its neighbours whose centre
    /// is nearest to y (−1 if none): the part of the interface a closest point y lies on. Ties
    /// (equal centre distances, y on a cell face) go by scan order; they need y exactly halfway
    /// between two cut cells of different components.
    int seed_near(const Grid<D>& g, const std::array<double, D>& y) const {
        const Index<D> base = cell_of(g, y);
        bool inside = true;
        for (int d = 0; d < D; ++d) inside = inside && base[d] >= 0 && base[d] < (g.periodic[d] ? g.n[d] : g.n[d] - 1);
        if (inside && is_cut(linear<D>(g, base))) return seed_of[linear<D>(g, base)];
        int best = -1;
        double best_e = 1e300;
        any_cut_around(g, base, [&](int s) {
            double e = 0;
            for (int d = 0; d < D; ++d) {
                double dx = seed[std::size_t(s)][d] - y[d];
                if (g.periodic[d]) dx -= g.length(d) * std::round(dx / g.length(d));
                e += dx * dx;
            }
            if (e < best_e) best_e = e, best = s;
            return false;
        });
        return best;
    }
};

} // namespace

/// Restores the area of every component of {φ < 0} after redistancing (2D): nodes are attributed
/// to the component their closest point lies on (foot_seed: the cut cell by it; else, where no
/// closest point was found, the nearest cut cell); φ_new += δ_k there with δ_k = ΔA_k / P_k.
/// (The nearest cut cell alone broke ties between two bubbles by scan order: a node halfway
/// between them got one bubble's δ and its mirror image the other's — B1 without surface
/// tension, 128×256: 3.2e-3 h of asymmetry at φ = 5.8 h, which the filter then brought to the
/// interface.)
template <int D>
void preserve_component_areas(const Grid<D>& g, const MeshView<D>& phi, int c, const CutCells<D>& cells,
                              const std::vector<int>& foot_seed, std::vector<real>& fresh, RedistanceReport& r) {
    if constexpr (D == 2) {
        std::vector<int> label;
        const int nc = label_phase(g, phi, c, label);
        if (nc == 0) return;
        std::vector<PhaseMeasures> before;
        measure_phase(g, phi, c, nullptr, 0, &label, nc, &before);
        // component of each seed: the label of a negative corner of its cut cell
        std::vector<int> seed_comp(cells.seed.size(), -1);
        {
            int id = 0;
            for (std::size_t k = 0; k < g.nodes(); ++k) {
                if (!cells.is_cut(k)) continue;
                const Index<2> i = unlinear<2>(g, k);
                for (int m = 0; m < 4 && seed_comp[std::size_t(id)] < 0; ++m) {
                    const Index<2> j = {(i[0] + (m & 1)) % g.n[0], (i[1] + (m >> 1)) % g.n[1]};
                    if (phi.at(c, j) < 0) seed_comp[std::size_t(id)] = label[std::size_t(j[1]) * g.n[0] + j[0]];
                }
                ++id;
            }
        }
        std::vector<int> node_comp(g.nodes(), -1);
        for (std::size_t k = 0; k < g.nodes(); ++k) {
            const int sd = foot_seed[k] >= 0 ? foot_seed[k] : cells.nearest[k];
            if (sd >= 0) node_comp[k] = seed_comp[std::size_t(sd)];
        }
        MeshField<2> work(g, 1, 0);
        auto w = work.view();
        double total0 = 0;
        for (const auto& b : before) total0 += b.area;
        double h = std::min(g.h[0], g.h[1]);
        // Newton on each component's area A(φ + δ) ≈ A + δ P: converges quadratically; stop once
        // every component is within 1e-12 relative (at most eight passes).
        for (int pass = 0; pass < 8; ++pass) {
            for_each_node<2>(g.n, [&](const Index<2>& i) { w.at(0, i) = fresh[std::size_t(i[1]) * g.n[0] + i[0]]; });
            // the new field's components, identified through the node attribution (topology may
            // not change in a redistancing: a node inside keeps its sign)
            std::vector<int> lab(g.nodes(), -1);
            for (std::size_t k = 0; k < g.nodes(); ++k)
                if (fresh[k] < 0) lab[k] = node_comp[k] >= 0 ? node_comp[k] : label[k];
            std::vector<PhaseMeasures> after;
            measure_phase(g, w, 0, nullptr, 0, &lab, nc, &after);
            if (pass == 0) {
                double dA = 0;
                for (int k = 0; k < nc; ++k) dA += std::abs(after[std::size_t(k)].area - before[std::size_t(k)].area);
                r.area_change = total0 > 0 ? dA / total0 : 0;
            }
            bool converged = true;
            for (int k = 0; k < nc; ++k)
                converged = converged && std::abs(after[std::size_t(k)].area - before[std::size_t(k)].area) <=
                                             1e-12 * before[std::size_t(k)].area;
            if (converged) break;
            std::vector<double> delta(std::size_t(nc), 0.0);
            for (int k = 0; k < nc; ++k) {
                const auto& a = after[std::size_t(k)];
                if (a.perimeter > 0) delta[std::size_t(k)] = (a.area - before[std::size_t(k)].area) / a.perimeter;
                r.max_shift = std::max(r.max_shift, std::abs(delta[std::size_t(k)]) / h);
            }
            for (std::size_t k = 0; k < g.nodes(); ++k)
                if (node_comp[k] >= 0) fresh[k] = real(fresh[k] + delta[std::size_t(node_comp[k])]);
        }
    }
}

/// Distance from x to the cell of centre c (the nearest periodic image), 0 inside it.
template <int D>
double box_distance(const Grid<D>& g, const std::array<double, D>& x, const std::array<double, D>& c) {
    double e = 0;
    for (int d = 0; d < D; ++d) {
        double dx = c[d] - x[d];
        if (g.periodic[d]) dx -= g.length(d) * std::round(dx / g.length(d));
        const double out = std::abs(dx) - 0.5 * g.h[d];
        if (out > 0) e += out * out;
    }
    return std::sqrt(e);
}

template <int D>
RedistanceReport redistance(const Grid<D>& g, const MeshView<D>& phi, int c, const std::type_identity_t<GhostRules<D>>& rules,
                            const RedistanceOptions& opt) {
    require(opt.band > 1, "redistance", "band ", opt.band, " cells (at least 1)");
    const int need = mesh_ghost_layers(opt.stencil, "redistance");
    require(phi.ghost >= need, "redistance", "stencil '", opt.stencil, "' needs ", need, " ghost layers, φ has ",
            phi.ghost);
    fill_ghosts(phi, c, rules);
    double h = g.h[0];
    for (int d = 1; d < D; ++d) h = std::min(h, g.h[d]);
    const double band = opt.band * h, tol = opt.tolerance * h, newton = std::min(opt.newton_band, opt.band) * h;
    const CutCells<D> cells(g, phi, c, newton + 2 * h);
    double slack = 0; // the zero level crosses a cut cell within half its diagonal of the centre
    for (int d = 0; d < D; ++d) slack += 0.25 * g.h[d] * g.h[d];
    slack = std::sqrt(slack) * (1 + 1e-9);
    std::ptrdiff_t rows = 1;
    for (int d = 1; d < D; ++d) rows *= g.n[d];
    std::vector<real> fresh(g.nodes());
    std::vector<int> foot_seed(g.nodes(), -1); // per node: the cut cell by its closest point
    struct RowReport {
        std::size_t band = 0, fallback = 0;
        double change = 0;
    };
    std::vector<RowReport> rr(static_cast<std::size_t>(rows));
    dispatch_stencil(
        opt.stencil,
        [&]<class S>() {
            for_each_row<D>(g.n, [&](const Index<D>& row) {
                std::ptrdiff_t k = 0, s = 1;
                for (int d = 1; d < D; ++d) k += row[d] * s, s *= g.n[d];
                RowReport& rep = rr[std::size_t(k)];
                std::vector<std::pair<double, int>> candidates;
                Index<D> i = row;
                for (i[0] = 0; i[0] < g.n[0]; ++i[0]) {
                    const double p0 = phi.at(c, i);
                    const std::size_t lin = linear<D>(g, i);
                    std::array<double, D> x;
                    for (int d = 0; d < D; ++d) x[d] = g.x(d, i[d]);
                    const double sign = p0 > 0 ? 1.0 : p0 < 0 ? -1.0 : 0.0;
                    double out = sign * band;
                    const int sid = cells.nearest[lin];
                    if (p0 == 0) {
                        out = 0;
                    } else if (sid >= 0) {
                        // Newton on the optimality system of min ½|y − x|² subject to φ(y) = 0:
                        // y − x + λ∇φ(y) = 0, φ(y) = 0 (quadratic convergence; the Hessian of the
                        // interpolant is exact), steps limited to one cell; a converged point must
                        // lie by a cut cell and be no farther than the nearest cut cell's centre
                        // allows. Starts: the node's own projection x − φ∇φ/|∇φ|² (local data; it
                        // gives the pruning bound early), then the cut cells in reach (below). A
                        // node no start resolves keeps the seed distance.
                        ++rep.band;
                        const double seed_dist = std::sqrt(cells.d2[lin]);
                        std::array<double, D> foot{}; // the projection start's closest point
                        std::array<double, D> g_last{}, g_foot{}; // ∇φ at Newton's last iterate, at the foot
                        bool back_to_foot = false;
                        auto closest = [&](std::array<double, D> y, double& dist, std::array<double, D>* at = nullptr) {
                            double lambda = 0;
                            bool ok = false;
                            for (int it = 0; it < opt.max_iterations; ++it) {
                                std::array<double, D> gy;
                                std::array<double, D * D> Hy;
                                const double v = sample_extended<S, D>(g, phi, c, y, gy, Hy);
                                g_last = gy;
                                if (it == 0) {
                                    double g2 = 0, xg = 0;
                                    for (int d = 0; d < D; ++d) g2 += gy[d] * gy[d], xg += (x[d] - y[d]) * gy[d];
                                    if (!(g2 > 0)) break;
                                    lambda = xg / g2;
                                }
                                std::array<double, (D + 1) * (D + 1)> M{};
                                std::array<double, D + 1> r{};
                                for (int a = 0; a < D; ++a) {
                                    for (int b2 = 0; b2 < D; ++b2) M[a * (D + 1) + b2] = (a == b2 ? 1.0 : 0.0) + lambda * Hy[a * D + b2];
                                    M[a * (D + 1) + D] = gy[a];
                                    M[D * (D + 1) + a] = gy[a];
                                    r[a] = -(y[a] - x[a] + lambda * gy[a]);
                                }
                                r[D] = -v;
                                if (!solve_small<D + 1>(M, r)) break;
                                double step2 = 0;
                                for (int d = 0; d < D; ++d) step2 += r[d] * r[d];
                                const double lim = step2 > h * h ? h / std::sqrt(step2) : 1.0;
                                for (int d = 0; d < D; ++d) y[d] += lim * r[d];
                                lambda += lim * r[D];
                                if (back_to_foot && step2 < 0.25 * h * h) { // a later start converging to the foot found first
                                    double f2 = 0;
                                    for (int d = 0; d < D; ++d) f2 += (y[d] - foot[d]) * (y[d] - foot[d]);
                                    if (f2 < 1e-2 * h * h) return false;
                                }
                                if (step2 < tol * tol) {
                                    ok = true;
                                    break;
                                }
                            }
                            double dist2 = 0;
                            for (int d = 0; d < D; ++d) dist2 += (x[d] - y[d]) * (x[d] - y[d]);
                            dist = std::sqrt(dist2);
                            if (at) *at = y;
                            return ok && dist <= seed_dist + slack && cells.near_cut(g, y);
                        };
                        double dist = 0;
                        bool found = false;
                        std::array<double, D> best{}; // the closest point found
                        {
                            std::array<double, D> gx;
                            std::array<double, D * D> Hx;
                            const double v = sample_extended<S, D>(g, phi, c, x, gx, Hx);
                            double g2 = 0;
                            for (int d = 0; d < D; ++d) g2 += gx[d] * gx[d];
                            if (g2 > 1e-12) {
                                std::array<double, D> y;
                                for (int d = 0; d < D; ++d) y[d] = x[d] - v * gx[d] / g2;
                                found = closest(y, dist, &foot);
                                best = foot, g_foot = g_last;
                            }
                        }
                        back_to_foot = found;
                        auto try_seed = [&](int s2) {
                            std::array<double, D> y = cells.seed[std::size_t(s2)];
                            for (int d = 0; d < D; ++d) // the image of the seed nearest to x
                                if (g.periodic[d]) y[d] = x[d] - (x[d] - y[d] - g.length(d) * std::round((x[d] - y[d]) / g.length(d)));
                            if (back_to_foot) { // a cell by the foot, facing the same way, leads back to it: skip it
                                double f2 = 0;
                                for (int d = 0; d < D; ++d) f2 += (y[d] - foot[d]) * (y[d] - foot[d]);
                                if (f2 < 2.25 * h * h) {
                                    // the cell's own ∇φ (its corners): across a film thinner than
                                    // 1.5 h the other side faces the other way and stays a start
                                    const auto gc = cells.corner_gradient(g, phi, c, s2);
                                    double dot = 0;
                                    for (int d = 0; d < D; ++d) dot += gc[d] * g_foot[d];
                                    if (dot > 0) return;
                                }
                            }
                            double d2 = 0;
                            std::array<double, D> at;
                            if (closest(y, d2, &at) && (!found || d2 < dist)) dist = d2, found = true, best = at;
                        };
                        {
                            // Then every cut cell that can hold the closest point (centre within the
                            // seed distance + 2 half-diagonals) is a start, nearest first, and the
                            // smallest distance wins; a start within 1.5 h of the projection's
                            // foot whose cell faces the same way is skipped, and one whose Newton
                            // comes back to the foot (within h/10, once its steps are below h/2)
                            // stops there (B2 at 1/64: 37 % fewer Newton iterations, the
                            // same metrics to the last digit printed). Near a medial axis
                            // (bubble centres, the film between two bubbles, a thin skirt) the other
                            // nearly equidistant parts of the interface are among the starts, so
                            // which cut cell is "nearest" among equidistant ones (a tie broken by
                            // scan order) no longer decides the result. The set is defined by
                            // distances alone, so mirror nodes get mirror sets.
                            const double reach = seed_dist + 2 * slack, reach2 = reach * reach;
                            std::array<int, D> r;
                            int boxes = 1;
                            for (int d = 0; d < D; ++d) r[d] = int(std::ceil(reach / g.h[d])) + 1, boxes *= 2 * r[d] + 1;
                            std::vector<std::pair<double, int>>& cand = candidates;
                            cand.clear();
                            for (int m = 0; m < boxes; ++m) { // the cells whose centre can be in reach
                                Index<D> j = i;
                                int mm = m;
                                bool inside = true;
                                for (int d = 0; d < D; ++d) {
                                    j[d] += mm % (2 * r[d] + 1) - r[d];
                                    mm /= 2 * r[d] + 1;
                                    if (g.periodic[d]) j[d] = ((j[d] % g.n[d]) + g.n[d]) % g.n[d];
                                    else inside = inside && j[d] >= 0 && j[d] < g.n[d];
                                }
                                if (!inside) continue;
                                const int s2 = cells.seed_of[linear<D>(g, j)];
                                if (s2 < 0) continue;
                                const auto& sc = cells.seed[std::size_t(s2)];
                                const double e = CutCells<D>::dist2(g, i, sc);
                                if (e > reach2) continue;
                                cand.emplace_back(box_distance<D>(g, x, sc), s2);
                            }
                            // nearest box first; a cell whose box is farther than the best
                            // distance cannot hold a closer point (its circumscribed circle,
                            // centre distance − half-diagonal, let 2–4 more cells per node start
                            // a Newton that came back to the same point)
                            std::sort(cand.begin(), cand.end());
                            for (const auto& [e, s2] : cand) {
                                if (found && e > dist) break;
                                try_seed(s2);
                            }
                        }
                        if (found) {
                            out = sign * std::min(dist, band);
                            foot_seed[lin] = cells.seed_near(g, best);
                        } else {
                            // the seed distance bounds the true one from above to within a cell;
                            // beyond the band both are clipped to it, and that is no failure
                            if (seed_dist < band) ++rep.fallback;
                            out = sign * std::min(seed_dist, band);
                        }
                    }
                    if (std::abs(p0) < 2 * h) rep.change = std::max(rep.change, std::abs(out - p0));
                    fresh[lin] = real(out);
                }
            });
        },
        "redistance");
    RedistanceReport r;
    for (const auto& x : rr) r.band_nodes += x.band, r.fallback += x.fallback, r.max_change = std::max(r.max_change, x.change);
    if constexpr (D == 2) {
        if (opt.preserve_area) preserve_component_areas(g, phi, c, cells, foot_seed, fresh, r);
    }
    for_each_row<D>(g.n, [&](const Index<D>& row) {
        const std::size_t lin = linear<D>(g, row);
        real* p = phi.comp(c) + phi.offset(row);
        for (int i = 0; i < g.n[0]; ++i) p[i] = fresh[lin + std::size_t(i)];
    });
    return r;
}

// ------------------------------------------------------------------------------------ phase measures (2D)

namespace {

/// Calls f(bi, bj) for the 4 neighbours of node (i, j) inside the mesh, across periodic axes.
template <class F>
void for_each_neighbour4(const Grid<2>& g, int i, int j, F&& f) {
    const int nb[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
    for (const auto& b : nb) {
        int bi = b[0], bj = b[1];
        if (bi < 0 || bi >= g.n[0]) {
            if (!g.periodic[0]) continue;
            bi = (bi + g.n[0]) % g.n[0];
        }
        if (bj < 0 || bj >= g.n[1]) {
            if (!g.periodic[1]) continue;
            bj = (bj + g.n[1]) % g.n[1];
        }
        f(bi, bj);
    }
}

} // namespace

int label_phase(const Grid<2>& g, const MeshView<2>& phi, int c, std::vector<int>& label) {
    const int nx = g.n[0], ny = g.n[1];
    label.assign(std::size_t(nx) * ny, -1);
    int count = 0;
    std::deque<int> queue;
    auto inside = [&](int i, int j) { return phi.at(c, {i, j}) < 0; };
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            if (label[std::size_t(j) * nx + i] >= 0 || !inside(i, j)) continue;
            label[std::size_t(j) * nx + i] = count;
            queue.push_back(j * nx + i);
            while (!queue.empty()) {
                const int q = queue.front();
                queue.pop_front();
                for_each_neighbour4(g, q % nx, q / nx, [&](int bi, int bj) {
                    const std::size_t k = std::size_t(bj) * nx + bi;
                    if (label[k] >= 0 || !inside(bi, bj)) return;
                    label[k] = count;
                    queue.push_back(int(k));
                });
            }
            ++count;
        }
    return count;
}

namespace {

struct Vertex {
    double x, y, s, f; // position, level set, field
};

/// Adds the part of triangle (a, b, c) where s < 0 to m.
void clip_triangle(const Vertex& a, const Vertex& b, const Vertex& c, PhaseMeasures& m) {
    const Vertex v[3] = {a, b, c};
    int neg = 0;
    for (const auto& p : v) neg += p.s < 0;
    if (neg == 0) return;
    auto tri = [&](const Vertex& p, const Vertex& q, const Vertex& r, double sign) {
        const double A = 0.5 * std::abs((q.x - p.x) * (r.y - p.y) - (r.x - p.x) * (q.y - p.y));
        m.area += sign * A;
        m.x += sign * A * (p.x + q.x + r.x) / 3;
        m.y += sign * A * (p.y + q.y + r.y) / 3;
        m.f += sign * A * (p.f + q.f + r.f) / 3;
    };
    auto cut = [](const Vertex& p, const Vertex& q) { // the zero of s on pq
        const double t = p.s / (p.s - q.s);
        return Vertex{p.x + t * (q.x - p.x), p.y + t * (q.y - p.y), 0.0, p.f + t * (q.f - p.f)};
    };
    if (neg == 3) {
        tri(a, b, c, 1);
        return;
    }
    // the odd vertex out: the single negative one (neg == 1) or the single non-negative one (neg == 2)
    int k = 0;
    for (int q = 0; q < 3; ++q)
        if ((v[q].s < 0) == (neg == 1)) k = q;
    const Vertex& o = v[k];
    const Vertex& p = v[(k + 1) % 3];
    const Vertex& q = v[(k + 2) % 3];
    const Vertex e1 = cut(o, p), e2 = cut(o, q);
    m.perimeter += std::hypot(e1.x - e2.x, e1.y - e2.y);
    if (neg == 1) {
        tri(o, e1, e2, 1);
    } else {
        tri(a, b, c, 1);
        tri(o, e1, e2, -1);
    }
}

} // namespace

PhaseMeasures measure_phase(const Grid<2>& g, const MeshView<2>& phi, int c, const MeshView<2>* field, int cf,
                            const std::vector<int>* label, int components, std::vector<PhaseMeasures>* per_component) {
    const int nx = g.n[0], ny = g.n[1];
    const int cx = g.cells(0), cy = g.cells(1);
    if (per_component) per_component->assign(std::size_t(std::max(components, 0)), PhaseMeasures{});
    // per cell row, then rows added in order
    std::vector<PhaseMeasures> rows(static_cast<std::size_t>(cy));
    std::vector<std::vector<PhaseMeasures>> rows_c(per_component ? std::size_t(cy) : 0);
#pragma omp parallel for schedule(static)
    for (int j = 0; j < cy; ++j) {
        PhaseMeasures& m = rows[std::size_t(j)];
        if (per_component) rows_c[std::size_t(j)].assign(std::size_t(components), PhaseMeasures{});
        const int j1 = (j + 1) % ny;
        for (int i = 0; i < cx; ++i) {
            const int i1 = (i + 1) % nx;
            const Index<2> id[4] = {{i, j}, {i1, j}, {i1, j1}, {i, j1}};
            double s[4], f[4];
            int neg = 0;
            for (int q = 0; q < 4; ++q) {
                s[q] = phi.at(c, id[q]);
                f[q] = field ? double(field->at(cf, id[q])) : 0.0;
                neg += s[q] < 0;
            }
            if (neg == 0) continue;
            const double x0 = g.x(0, i), y0 = g.x(1, j), hx = g.h[0], hy = g.h[1];
            PhaseMeasures cell;
            if (neg == 4) {
                const double A = hx * hy;
                cell.area = A;
                cell.x = A * (x0 + 0.5 * hx);
                cell.y = A * (y0 + 0.5 * hy);
                cell.f = A * 0.25 * (f[0] + f[1] + f[2] + f[3]);
            } else {
                const Vertex v[4] = {{x0, y0, s[0], f[0]}, {x0 + hx, y0, s[1], f[1]}, {x0 + hx, y0 + hy, s[2], f[2]}, {x0, y0 + hy, s[3], f[3]}};
                const Vertex ctr{x0 + 0.5 * hx, y0 + 0.5 * hy, 0.25 * (s[0] + s[1] + s[2] + s[3]), 0.25 * (f[0] + f[1] + f[2] + f[3])};
                for (int q = 0; q < 4; ++q) clip_triangle(ctr, v[q], v[(q + 1) % 4], cell);
            }
            m.area += cell.area, m.x += cell.x, m.y += cell.y, m.f += cell.f, m.perimeter += cell.perimeter;
            if (per_component) {
                int lab = -1;
                for (int q = 0; q < 4 && lab < 0; ++q)
                    if (s[q] < 0) lab = (*label)[std::size_t(id[q][1]) * nx + id[q][0]];
                if (lab >= 0 && lab < components) {
                    PhaseMeasures& pc = rows_c[std::size_t(j)][std::size_t(lab)];
                    pc.area += cell.area, pc.x += cell.x, pc.y += cell.y, pc.f += cell.f, pc.perimeter += cell.perimeter;
                }
            }
        }
    }
    PhaseMeasures t;
    for (int j = 0; j < cy; ++j) {
        const auto& m = rows[std::size_t(j)];
        t.area += m.area, t.x += m.x, t.y += m.y, t.f += m.f, t.perimeter += m.perimeter;
        if (per_component)
            for (int k = 0; k < components; ++k) {
                auto& pc = (*per_component)[std::size_t(k)];
                const auto& r = rows_c[std::size_t(j)][std::size_t(k)];
                pc.area += r.area, pc.x += r.x, pc.y += r.y, pc.f += r.f, pc.perimeter += r.perimeter;
            }
    }
    return t;
}

// ------------------------------------------------------------------------------ biharmonic filter

template <int D>
void biharmonic_filter(const MeshView<D>& phi, int c, const std::type_identity_t<GhostRules<D>>& rules, double strength,
                       double interface_eps, const MeshView<D>& work) {
    require(strength >= 0 && strength <= 1, "biharmonic_filter", "strength ", strength, " (allowed 0..1)");
    require(phi.ghost >= 1 && work.ghost >= 1 && work.ncomp >= 2, "biharmonic_filter",
            "φ needs 1 ghost layer, the work mesh 2 components and 1 ghost layer");
    for (int d = 0; d < D; ++d) require(phi.n[d] == work.n[d], "biharmonic_filter", "φ and the work mesh differ on axis ", d);
    // work[co] = L(f[cf]) on the interior, from f with filled ghosts; the 5-point (7-point)
    // Laplacian commutes with the periodic and mirror images, so Lφ takes φ's ghost rules
    const auto laplacian = [&](const MeshView<D>& f, int cf, int co) {
        for_each_row<D>(phi.n, [&](const Index<D>& row) {
            const real* p = f.comp(cf) + f.offset(row);
            real* o = work.comp(co) + work.offset(row);
            for (int i = 0; i < phi.n[0]; ++i) {
                double l = 0;
                for (int a = 0; a < D; ++a) l += double(p[i + f.stride[a]]) - 2.0 * p[i] + p[i - f.stride[a]];
                o[i] = real(l);
            }
        });
    };
    fill_ghosts(phi, c, rules);
    laplacian(phi, c, 0);
    fill_ghosts(work, 0, rules);
    laplacian(work, 0, 1); // work[1] = L²φ
    // area-neutral: m = Σ δ_ε(φ) L²φ / Σ δ_ε(φ) over the interface (one serial pass: the same sum
    // at any thread count), so that the zero level does not move on average
    double m = 0;
    if (interface_eps > 0) {
        double num = 0, den = 0;
        for_each_node<D>(phi.n, [&](const Index<D>& i) {
            const double dl = smoothed_delta(phi.at(c, i), interface_eps);
            num += dl * work.at(1, i), den += dl;
        });
        m = den > 0 ? num / den : 0;
    }
    const double beta = strength / (16.0 * D * D);
    for_each_row<D>(phi.n, [&](const Index<D>& row) {
        real* p = phi.comp(c) + phi.offset(row);
        const real* l2 = work.comp(1) + work.offset(row);
        for (int i = 0; i < phi.n[0]; ++i) p[i] = real(p[i] - beta * (l2[i] - m));
    });
}

PhaseAreaShift restore_phase_area(const Grid<2>& g, const MeshView<2>& phi, int c, double target) {
    require(target > 0, "restore_phase_area", "target area ", target, " (must be > 0)");
    auto shift = [&](double d) {
        for_each_row<2>(g.n, [&](const Index<2>& row) {
            real* p = phi.comp(c) + phi.offset(row);
            for (int i = 0; i < g.n[0]; ++i) p[i] = real(p[i] - d);
        });
    };
    double delta = 0, prev_delta = 0, prev_area = 0, before = 0;
    for (int pass = 0; pass < 8; ++pass) {
        const PhaseMeasures m = measure_phase(g, phi, c, nullptr, 0);
        if (pass == 0) before = m.area;
        if (std::abs(m.area - target) <= 1e-12 * target || !(m.perimeter > 0)) break;
        double slope = m.perimeter;
        if (pass > 0 && delta != prev_delta) {
            const double s = (m.area - prev_area) / (delta - prev_delta);
            if (s > 0.1 * m.perimeter && s < 10 * m.perimeter) slope = s;
        }
        const double step = (target - m.area) / slope;
        prev_delta = delta, prev_area = m.area;
        delta += step;
        shift(step);
    }
    return {delta, before};
}

ComponentAreaShift restore_component_areas(const Grid<2>& g, const MeshView<2>& phi, int c,
                                           const std::vector<double>& targets, int layers) {
    for (double t : targets) require(t > 0, "restore_component_areas", "target area ", t, " (must be > 0)");
    require(layers >= 1, "restore_component_areas", "layers ", layers, " (at least 1)");
    ComponentAreaShift r;
    std::vector<int> label;
    const int nc = label_phase(g, phi, c, label);
    if (nc == 0 || std::size_t(nc) != targets.size()) return r;
    const int nx = g.n[0], ny = g.n[1];
    // Regions, layer by layer: a node joins at layer L the one component its 4 neighbours of layer
    // L − 1 belong to; reached from two at once, it joins none (−2) and stops the front there.
    std::vector<int> region(label), layer(label.size(), -1), next(label.size());
    for (std::size_t k = 0; k < label.size(); ++k)
        if (label[k] >= 0) layer[k] = 0;
    for (int L = 1; L <= layers; ++L) {
        next = region;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const std::size_t k = std::size_t(j) * nx + i;
                if (region[k] != -1) continue;
                int found = -1;
                for_each_neighbour4(g, i, j, [&](int bi, int bj) {
                    const std::size_t q = std::size_t(bj) * nx + bi;
                    if (layer[q] != L - 1 || region[q] < 0) return;
                    found = found == -1 || found == region[q] ? region[q] : -2;
                });
                next[k] = found;
            }
        for (std::size_t k = 0; k < region.size(); ++k)
            if (region[k] == -1 && next[k] != -1) region[k] = next[k], layer[k] = L;
    }
    std::vector<double> delta(std::size_t(nc), 0.0), prev_delta(std::size_t(nc), 0.0), prev_area(std::size_t(nc), 0.0);
    std::vector<int> lab(label.size());
    std::vector<real> entry(label.size()); // φ on entry: put back if Newton does not converge
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) entry[std::size_t(j) * nx + i] = phi.at(c, {i, j});
    bool converged = false;
    double worst = 0; // max_k |A_k − target_k|/target_k at the last measure
    for (int pass = 0; pass < 16 && !converged; ++pass) {
        // the shifted field's components through the regions (a node that turned negative joins
        // its region's component; the count cannot change within a region)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const std::size_t k = std::size_t(j) * nx + i;
                lab[k] = phi.at(c, {i, j}) < 0 ? (region[k] >= 0 ? region[k] : label[k]) : -1;
            }
        std::vector<PhaseMeasures> m;
        measure_phase(g, phi, c, nullptr, 0, &lab, nc, &m);
        if (pass == 0)
            for (const auto& a : m) r.area_before.push_back(a.area);
        converged = true;
        worst = 0;
        std::vector<double> step(std::size_t(nc), 0.0);
        for (int k = 0; k < nc; ++k) {
            const auto& a = m[std::size_t(k)];
            const double t = targets[std::size_t(k)];
            worst = std::max(worst, std::abs(a.area - t) / t);
            if (std::abs(a.area - t) <= 1e-12 * t) continue;
            converged = false;
            if (!(a.perimeter > 0)) { // a component that vanished: nothing to shift, no convergence
                worst = std::numeric_limits<double>::infinity();
                continue;
            }
            // slope dA_k/dδ_k: P_k, then the secant (where the film between components is a few
            // cells thin the perimeter underestimates it by a third, and Newton only oscillates in)
            double slope = a.perimeter;
            const std::size_t q = std::size_t(k);
            if (pass > 0 && delta[q] != prev_delta[q]) {
                const double sec = (a.area - prev_area[q]) / (delta[q] - prev_delta[q]);
                if (sec > 0.1 * a.perimeter && sec < 10 * a.perimeter) slope = sec;
            }
            prev_delta[q] = delta[q], prev_area[q] = a.area;
            step[q] = (t - a.area) / slope;
        }
        if (converged || pass == 15) break;
        for (int k = 0; k < nc; ++k) delta[std::size_t(k)] += step[std::size_t(k)];
        for_each_row<2>(g.n, [&](const Index<2>& row) {
            real* p = phi.comp(c) + phi.offset(row);
            const std::size_t k0 = std::size_t(row[1]) * nx;
            for (int i = 0; i < nx; ++i)
                if (region[k0 + i] >= 0) p[i] = real(p[i] - step[std::size_t(region[k0 + i])]);
        });
    }
    // Two regions can touch without a node between them (a gap of an even number of nodes): a
    // shift that closes it joins the bubbles while the regions still count them apart.
    std::vector<int> relabel;
    const bool joined = label_phase(g, phi, c, relabel) != nc;
    if (joined || (!converged && worst > 1e-9)) {
        // A shift across a film a cell thin (just before a merger) changes the areas by jumps the
        // slope P_k does not see (B1 at 64x128: 5 of 520 steps end at 2e-12 … 7e-4 after 16
        // passes): left within 1e-9, φ keeps the shifts; else, or if the shift joined (or split)
        // components, it is put back as it came, and the caller corrects the phase.
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) phi.at(c, {i, j}) = entry[std::size_t(j) * nx + i];
        return r;
    }
    r.applied = true;
    for (double d : delta) r.max_delta = std::max(r.max_delta, std::abs(d));
    return r;
}

#define PMF_INSTANTIATE(D)                                                                                           \
    template void biharmonic_filter<D>(const MeshView<D>&, int, const GhostRules<D>&, double, double, const MeshView<D>&); \
    template void curvature<D>(const Grid<D>&, const MeshView<D>&, int, const MeshView<D>&, int, int, double, double); \
    template void extend_along_normals<D>(std::string_view, const Grid<D>&, const MeshView<D>&, int, const MeshView<D>&, \
                                          int, double, const MeshView<D>&, int);                                       \
    template RedistanceReport redistance<D>(const Grid<D>&, const MeshView<D>&, int, const GhostRules<D>&,          \
                                            const RedistanceOptions&);                                              \
    template double interpolate<D>(std::string_view, const Grid<D>&, const MeshView<D>&, int,                       \
                                   const std::array<double, D>&, std::array<double, D>*);
PMF_INSTANTIATE(2)
PMF_INSTANTIATE(3)
#undef PMF_INSTANTIATE

} // namespace pmf::kernels
