// Tuned P2M / M2P, templated on the xsimd architecture; instantiated per ISA in kernels/arch/.
// See particle_mesh.hpp for the formulas and the parallel scheme.
#pragma once
#include "kernels/particle_mesh.hpp"
#include "kernels/simd.hpp"
#include "kernels/stencil_dispatch.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <limits>

namespace pmf::kernels {

namespace pm_detail {

using simd::Batch;
using simd::width;

/// Geometry in the form the inner loops want.
template <int D>
struct Geometry {
    std::array<real, D> lo, inv_h, xmin, xmax;
    std::array<real, D> period; ///< cells of a periodic axis, 0 otherwise
    explicit Geometry(const Grid<D>& g) {
        for (int d = 0; d < D; ++d) {
            lo[d] = real(g.lo[d]);
            inv_h[d] = real(1.0 / g.h[d]);
            xmin[d] = real(g.lo[d]);
            xmax[d] = real(g.hi(d));
            period[d] = g.periodic[d] ? real(g.n[d]) : real(0);
        }
    }
};

/// One particle located on the mesh: cell and 1D weights per axis. The unused parameter A keeps
/// the per-ISA copies distinct symbols (see simd.hpp).
template <class A, class S, int D>
struct ScalarLocation {
    std::array<int, D> cell;
    real w[D][S::support];
    bool in_domain;

    ScalarLocation(const Geometry<D>& g, const std::array<const real*, D>& pos, std::size_t p) {
        in_domain = true;
        for (int d = 0; d < D; ++d) {
            const real x = pos[d][p];
            in_domain = in_domain && x >= g.xmin[d] && x <= g.xmax[d];
            const real t = (x - g.lo[d]) * g.inv_h[d];
            const real j = std::floor(t + real(cell_offset<S>));
            cell[d] = in_domain ? int(j) : 0;
            S::weights(real(t - j), w[d]);
        }
    }
    template <class V>
    std::ptrdiff_t first_node(const V& v) const {
        std::ptrdiff_t o = 0;
        for (int d = 0; d < D; ++d) o += std::ptrdiff_t(cell[d] - S::shift) * v.stride[d];
        return o;
    }
};

/// Calls f(row offset from the first node, row weight) for the support^(D-1) x-rows of one particle.
template <class A, class S, int D, class V, class F>
PMF_INLINE void for_each_particle_row(const ScalarLocation<A, S, D>& l, const V& v, F&& f) {
    constexpr int s = S::support;
    if constexpr (D == 1) {
        f(std::ptrdiff_t(0), real(1));
    } else if constexpr (D == 2) {
        for (int j = 0; j < s; ++j) f(j * v.stride[1], l.w[1][j]);
    } else {
        for (int k = 0; k < s; ++k)
            for (int j = 0; j < s; ++j) f(j * v.stride[1] + k * v.stride[2], l.w[1][j] * l.w[2][k]);
    }
}

/// W consecutive particles located on the mesh: weights as batches, cells as reals.
template <class A, class S, int D>
struct BatchLocation {
    static constexpr int W = width<A>;
    Batch<A> w[D][S::support];
    alignas(64) real cell[D][W];
    bool in_domain;

    BatchLocation(const Geometry<D>& g, const std::array<const real*, D>& pos, std::size_t p) {
        auto ok = Batch<A>(real(0)) == Batch<A>(real(0));
        for (int d = 0; d < D; ++d) {
            const Batch<A> x = Batch<A>::load_unaligned(pos[d] + p);
            ok = ok && (x >= Batch<A>(g.xmin[d])) && (x <= Batch<A>(g.xmax[d]));
            const Batch<A> t = (x - Batch<A>(g.lo[d])) * Batch<A>(g.inv_h[d]);
            const Batch<A> j = xsimd::floor(t + Batch<A>(real(cell_offset<S>)));
            S::weights(Batch<A>(t - j), w[d]);
            j.store_aligned(cell[d]);
        }
        in_domain = xsimd::all(ok);
    }
    /// Lanes in consecutive x-cells of one row (the remeshed lattice).
    bool lattice() const {
        auto ok = Batch<A>::load_aligned(cell[0]) == Batch<A>(cell[0][0]) + simd::iota<A>();
        for (int d = 1; d < D; ++d) ok = ok && (Batch<A>::load_aligned(cell[d]) == Batch<A>(cell[d][0]));
        return xsimd::all(ok);
    }
    bool slow_axis_within(real lo, real hi) const {
        const Batch<A> c = Batch<A>::load_aligned(cell[D - 1]);
        return xsimd::all((c >= Batch<A>(lo)) && (c <= Batch<A>(hi)));
    }
    template <class V>
    std::ptrdiff_t first_node(const V& v) const {
        std::ptrdiff_t o = 0;
        for (int d = 0; d < D; ++d) o += std::ptrdiff_t(int(cell[d][0]) - S::shift) * v.stride[d];
        return o;
    }

    /// Periodic axes: takes lanes that crossed the seam (a lattice particle at node 0 that moved
    /// below lo wraps to cell n − 1) back by ±n next to their neighbours, relative to lane W/2.
    /// They then touch ghost nodes, which M2P reads filled and P2M's caller folds, and the batch
    /// is a lattice (or lattice groups) again. Weights are unchanged (n is an integer). A lane
    /// moves only to cell −1 or n (a crossing by less than a cell), so its footprint stays inside
    /// the ghost layers (≥ reach + 1).
    void unwrap(const Geometry<D>& g) {
        for (int d = 0; d < D; ++d) {
            if (g.period[d] == 0) continue;
            const real ref = cell[d][W / 2] - (d == 0 ? real(W / 2) : real(0));
            for (int l = 0; l < W; ++l) {
                const real rel = cell[d][l] - (d == 0 ? real(l) : real(0)) - ref;
                // Only to cell −1 or n: the footprint then stays inside ghost ≥ reach + 1.
                const real n = g.period[d], c = cell[d][l];
                const real k = rel > n / 2 && c == n - 1 ? real(-1) : rel < -n / 2 && c == 0 ? real(1) : real(0);
                cell[d][l] = c + k * n;
            }
        }
    }
    /// lattice(), after unwrap() if the batch is not one as located (the lanes then stay unwrapped
    /// for groups()).
    bool lattice_after_unwrap(const Geometry<D>& g) {
        if (lattice()) return true;
        unwrap(g);
        return lattice();
    }

    /// Lanes that are a lattice up to a one-cell offset per axis (where the displacement changes
    /// sign inside the batch): splits them into groups of equal offset, each a lattice batch with a
    /// 0/1 lane mask and its own first node. Returns the number of groups, 0 if some offset exceeds
    /// one cell (then the caller goes particle by particle).
    struct Group {
        std::ptrdiff_t first_node;
        Batch<A> mask;
    };
    template <class V>
    int groups(const V& v, Group* g) const {
        // Offsets e_d = cell_d − cell_d[lane 0] (− lane along x) as vectors, each lane's group
        // as one key Σ_d 3^d (e_d + 1); then one compare per group.
        Batch<A> key(real(0)), scale(real(1));
        auto ok = key == key;
        alignas(64) real e[D][W];
        for (int d = 0; d < D; ++d) {
            const Batch<A> c = Batch<A>::load_aligned(cell[d]);
            const Batch<A> ed = c - Batch<A>(cell[d][0]) - (d == 0 ? simd::iota<A>() : Batch<A>(real(0)));
            ok = ok && (xsimd::abs(ed) <= Batch<A>(real(1)));
            ed.store_aligned(e[d]);
            key = xsimd::fma(ed + Batch<A>(real(1)), scale, key);
            scale *= Batch<A>(real(3));
        }
        if (!xsimd::all(ok)) return 0;
        alignas(64) real k[W];
        key.store_aligned(k);
        const std::ptrdiff_t base = first_node(v);
        const Batch<A> one(real(1)), zero(real(0));
        unsigned done = 0;
        int ng = 0;
        for (int l0 = 0; l0 < W; ++l0) {
            if (done >> l0 & 1u) continue;
            std::ptrdiff_t off = base;
            for (int d = 0; d < D; ++d) off += std::ptrdiff_t(e[d][l0]) * v.stride[d];
            for (int l = l0; l < W; ++l) done |= unsigned(k[l] == k[l0]) << l;
            g[ng++] = {off, xsimd::select(key == Batch<A>(k[l0]), one, zero)};
        }
        return ng;
    }
};

/// Calls f(row offset, row weight) for the support^(D-1) rows of a lattice batch.
template <class A, class S, int D, class V, class F>
PMF_INLINE void for_each_row(const BatchLocation<A, S, D>& l, const V& v, F&& f) {
    constexpr int s = S::support;
    if constexpr (D == 1) {
        f(std::ptrdiff_t(0), Batch<A>(real(1)));
    } else if constexpr (D == 2) {
        for (int j = 0; j < s; ++j) f(j * v.stride[1], l.w[1][j]);
    } else {
        for (int k = 0; k < s; ++k)
            for (int j = 0; j < s; ++j) f(j * v.stride[1] + k * v.stride[2], l.w[1][j] * l.w[2][k]);
    }
}

/// Prefetches, for a lattice batch whose footprint starts at `first`, the mesh line that the batch
/// at the same x in the next particle row (y + 1) will touch first: the row one past the footprint
/// in y, at every z of the footprint. In mesh order that line is otherwise first requested a whole
/// particle row later, from L3, by up to support^(D-1)·ncomp streams at once (too many for the
/// hardware prefetcher in 3D).
template <class S, int D, int Rw, class V>
PMF_INLINE void prefetch_next_row(const real* first, const V& v) {
    if constexpr (D >= 2) {
        constexpr int nz = D == 3 ? S::support : 1;
        constexpr std::ptrdiff_t line = alignment / sizeof(real); // the footprint's second line
        for (int k = 0; k < nz; ++k)
            __builtin_prefetch(first + S::support * v.stride[1] + (D == 3 ? k * v.stride[D - 1] : 0) + line, Rw, 3);
    }
}

// ---------------------------------------------------------------------------------------------- P2M

template <int D>
struct P2MContext {
    Geometry<D> geo;
    const P2MArgs<D>& a;
    int halo_cells; ///< how far (in cells) a tile's particles may leave their slab
};

/// One particle: its x-rows as vectors (RowVector), support^(D-1) vector updates per field.
template <class A, class S, int D>
inline void deposit_scalar(const P2MContext<D>& c, const ScalarLocation<A, S, D>& l, std::size_t p) {
    const std::ptrdiff_t base = l.first_node(c.a.out);
    const simd::RowVector<S::support, A> wx(l.w[0]);
    for (int f = 0; f < c.a.ncomp; ++f) {
        real* out = c.a.out.comp(f) + base;
        const real q = c.a.values[f][p];
        for_each_particle_row(l, c.a.out, [&](std::ptrdiff_t row, real wr) { wx.scatter(out + row, q * wr); });
    }
}

/// One mesh row of W lattice particles: node first + l + k receives wx[k]·wr (lane l), placed by
/// scatter_row with its full-width tail.
template <int S, class A>
PMF_INLINE void deposit_row(real* first, const Batch<A> (&wx)[S], const Batch<A>& wr) {
    Batch<A> v[S];
    for (int k = 0; k < S; ++k) v[k] = wx[k] * wr;
    simd::scatter_row<S, A, true>(first, v);
}

/// W lattice particles (or the lanes of one group, `mask`): rows formed in registers.
template <class A, class S, int D>
PMF_INLINE void deposit_lattice(const P2MContext<D>& c, const BatchLocation<A, S, D>& l, std::size_t p,
                                std::ptrdiff_t base, const std::type_identity_t<Batch<A>>* mask, int only = -1) {
    constexpr int s = S::support;
    for (int f = only < 0 ? 0 : only; f < (only < 0 ? c.a.ncomp : only + 1); ++f) {
        Batch<A> q = Batch<A>::load_unaligned(c.a.values[f] + p);
        if (mask) q *= *mask;
        real* const out = c.a.out.comp(f) + base;
        prefetch_next_row<S, D, 1>(out, c.a.out);
        for_each_row(l, c.a.out, [&](std::ptrdiff_t row, const Batch<A>& wr) PMF_LAMBDA_INLINE {
            deposit_row<s, A>(out + row, l.w[0], wr * q);
        });
    }
}

/// The weights along axis `a` of two lattice groups one node apart along it (masks m_lo, m_hi):
/// u_k = m_lo w_a,k + m_hi w_a,k−1, k = 0..s, each lane's own weights at its own offset.
template <class A, class S, int D, int a>
PMF_INLINE void blended_weights(const BatchLocation<A, S, D>& l, const Batch<A>& m_lo, const Batch<A>& m_hi,
                                Batch<A> (&u)[S::support + 1]) {
    constexpr int s = S::support;
    u[0] = l.w[a][0] * m_lo;
    for (int k = 1; k < s; ++k) u[k] = xsimd::fma(l.w[a][k], m_lo, l.w[a][k - 1] * m_hi);
    u[s] = l.w[a][s - 1] * m_hi;
}

/// If the two groups gr[0], gr[1] of a batch are one node apart along one axis (strides of the
/// view), calls f(axis as a std::integral_constant, lower group, upper group) and returns true.
template <int D, class G, class F>
PMF_INLINE bool with_adjacent_axis(const G* gr, const std::array<std::ptrdiff_t, D>& stride, F&& f) {
    const int lo = gr[0].first_node < gr[1].first_node ? 0 : 1;
    const std::ptrdiff_t step = gr[1 - lo].first_node - gr[lo].first_node;
    bool done = false;
    simd::static_for<D>([&](auto ac) PMF_LAMBDA_INLINE {
        if (!done && step == stride[decltype(ac)::value]) {
            f(ac, gr[lo], gr[1 - lo]);
            done = true;
        }
    });
    return done;
}

/// Two lattice groups of a batch one cell apart along axis `a` (lower group first, masks m_lo and
/// m_hi): one footprint of s + 1 nodes along a, whose weights are u_k = m_lo w_a,k + m_hi w_a,k−1
/// (each lane's own weights at its own offset), s along the other axes. That is (s + 1) s^(D−2)
/// rows, or s^(D−1) rows one node wider along x, where the groups one after the other take
/// 2 s^(D−1). Where the displacement changes sign inside a batch this is the usual case.
template <class A, class S, int D, int a>
PMF_INLINE void deposit_adjacent(const P2MContext<D>& c, const BatchLocation<A, S, D>& l, std::size_t p,
                                 std::ptrdiff_t base, const Batch<A>& m_lo, const Batch<A>& m_hi,
                                 const Batch<A>* keep, int only) {
    constexpr int s = S::support;
    Batch<A> u[s + 1];
    blended_weights<A, S, D, a>(l, m_lo, m_hi, u);
    // Weights per axis: the blended ones along a, the located ones elsewhere.
    const auto w = [&](int d, int k) PMF_LAMBDA_INLINE { return d == a ? u[k] : l.w[d][k]; };
    constexpr int ny = D >= 2 ? (a == 1 ? s + 1 : s) : 1, nz = D == 3 ? (a == 2 ? s + 1 : s) : 1;
    for (int f = only < 0 ? 0 : only; f < (only < 0 ? c.a.ncomp : only + 1); ++f) {
        Batch<A> q = Batch<A>::load_unaligned(c.a.values[f] + p);
        if (keep) q *= *keep;
        real* const out = c.a.out.comp(f) + base;
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j) {
                Batch<A> wr = q;
                if constexpr (D >= 2) wr *= w(1, j);
                if constexpr (D == 3) wr *= w(2, k);
                const std::ptrdiff_t row = (D >= 2 ? j * c.a.out.stride[1] : 0) + (D == 3 ? k * c.a.out.stride[D - 1] : 0);
                if constexpr (a == 0) {
                    deposit_row<s + 1, A>(out + row, u, wr);
                } else {
                    deposit_row<s, A>(out + row, l.w[0], wr);
                }
            }
    }
}

/// q · w_k(y): the stencil's own form where it has one, else the weights times q.
template <class S, class T>
PMF_INLINE void weights_scaled(T y, T q, T* w) {
    if constexpr (requires { S::weights_scaled(y, q, w); }) {
        S::weights_scaled(y, q, w);
    } else {
        S::weights(y, w);
        for (int k = 0; k < S::support; ++k) w[k] *= q;
    }
}

/// 2D lattice tiles (rows of L = n_x particles, one per node, in mesh order), column by column: the
/// batches at one x of consecutive particle rows share their x-cells, so the s particle rows that
/// reach a mesh row are summed lane by lane before the slides that place them there:
///   Q_{m,k} = Σ_r w_x,k^(r) · w_y,m−y_r^(r) q^(r),   row m += Σ_k slide_k(Q_{m,k}),
/// s² FMAs per batch and one scatter_row per mesh row, where deposit_lattice does one per particle
/// row and mesh row (s times the slides). The s − 1 unfinished mesh rows wait in registers (s ≤ 4:
/// s² accumulators and 2s weights fit the 32 AVX-512 registers). A batch that does not continue
/// the column (not a lattice, another x-cell, not the next y-cell, outside the slab's band) ends
/// the run and goes to other(p, f, nullptr). Lanes of a continuing batch that sit in another cell
/// go to the mesh from the same weights if they form one group at a one-cell offset, else to
/// other(p, f, mask of those lanes); the L mod W particles at the end of each row to tail(p).
template <class A, class S, class Other, class Tail>
void deposit_columns(const P2MContext<2>& c, std::size_t b, std::size_t e, real band_lo, real band_hi, Other&& other,
                     Tail&& tail) {
    constexpr int s = S::support, W = width<A>;
    const std::size_t L = std::size_t(c.a.grid.n[0]), rows = (e - b) / L, nbx = L / W;
    const std::ptrdiff_t sy = c.a.out.stride[1];
    // Locals, not references into c: the compiler cannot prove that the mesh stores leave them be.
    const std::array<const real*, 2> pos = c.a.pos;
    const std::array<real, 2> lo = c.geo.lo, inv_h = c.geo.inv_h, xmin = c.geo.xmin, xmax = c.geo.xmax;
    const Batch<A> lanes = simd::iota<A>();
    for (int f = 0; f < c.a.ncomp; ++f) {
        real* const out = c.a.out.comp(f);
        const real* const values = c.a.values[f];
        for (std::size_t X = 0; X < nbx; ++X) {
            Batch<A> Q[s][s];
            for (auto& row : Q)
                for (auto& q : row) q = Batch<A>(real(0));
            bool run = false;        // Q is all zero whenever run is false
            std::ptrdiff_t next = 0; // first node of pending mesh row 0
            real x0 = 0, y = 0;
            Batch<A> xrun(real(0)); // x0 + lane
            const auto flush = [&]() PMF_LAMBDA_INLINE {
                if (!run) return;
                for (int m = 0; m + 1 < s; ++m) {
                    simd::scatter_row<s, A, true>(out + next + m * sy, Q[m]);
                    for (int k = 0; k < s; ++k) Q[m][k] = Batch<A>(real(0));
                }
                run = false;
            };
            for (std::size_t r = 0; r < rows; ++r) {
                const std::size_t p = b + r * L + X * W;
                Batch<A> w[2][s];
                // Continues the run (cells x0 + lane, y + 1), or starts one at lane 0's cells:
                // checked on the located cells in registers, inside the domain and the band;
                // anything else takes the general path.
                auto match = Batch<A>(real(0)) == Batch<A>(real(0)), inside = match;
                Batch<A> j[2], t[2];
                for (int d = 0; d < 2; ++d) {
                    const Batch<A> x = Batch<A>::load_unaligned(pos[d] + p);
                    inside = inside && (x >= Batch<A>(xmin[d])) && (x <= Batch<A>(xmax[d]));
                    t[d] = (x - Batch<A>(lo[d])) * Batch<A>(inv_h[d]);
                    j[d] = xsimd::floor(t[d] + Batch<A>(real(cell_offset<S>)));
                }
                if (!run) {
                    x0 = simd::first_lane(j[0]);
                    y = simd::first_lane(j[1]) - 1;
                    xrun = Batch<A>(x0) + lanes;
                }
                match = match && (j[0] == xrun) && (j[1] == Batch<A>(y + 1));
                const Batch<A> q = Batch<A>::load_unaligned(values + p);
                S::weights(Batch<A>(t[0] - j[0]), w[0]);
                weights_scaled<S>(Batch<A>(t[1] - j[1]), q, w[1]); // y-weights times q
                // Where the displacement changes sign inside the batch, the lanes that still
                // continue the run stay in it and the others go to `other`.
                const bool more = y + 1 >= band_lo && y + 1 <= band_hi && xsimd::all(inside) && xsimd::any(match);
                const bool partial = more && !xsimd::all(match);
                if (more) {
                    if (!run) {
                        run = true;
                        next = std::ptrdiff_t(x0 - S::shift) * c.a.out.stride[0] + std::ptrdiff_t(y + 1 - S::shift) * sy;
                    }
                    y += 1;
                } else {
                    BatchLocation<A, S, 2> l(c.geo, c.a.pos, p);
                    // The band on the unwrapped cells, as batch() checks it.
                    const bool lattice = l.in_domain && l.lattice_after_unwrap(c.geo) && l.slow_axis_within(band_lo, band_hi);
                    flush();
                    if (!lattice) {
                        other(p, f, nullptr);
                        continue;
                    }
                    run = true;
                    x0 = l.cell[0][0];
                    xrun = Batch<A>(x0) + lanes;
                    y = l.cell[1][0];
                    next = l.first_node(c.a.out);
                    for (int k = 0; k < s; ++k) w[0][k] = l.w[0][k], w[1][k] = l.w[1][k] * q;
                }
                // The next column's lines of this row: in column order no hardware stream covers
                // them (rows are a mesh or particle row apart).
                __builtin_prefetch(pos[0] + p + 2 * W, 0, 3);
                __builtin_prefetch(pos[1] + p + 2 * W, 0, 3);
                __builtin_prefetch(values + p + 2 * W, 0, 3);
                __builtin_prefetch(out + next + 3 * W - 1, 1, 3);
                if (partial) {
                    // The other lanes: one lattice group at a one-cell offset (ex, ey) — the usual
                    // case, where the displacement changes sign inside the batch — deposited
                    // straight from these weights; anything else by `other`.
                    const Batch<A> zero(real(0)), big(real(4));
                    const Batch<A> off[2] = {j[0] - xrun, j[1] - Batch<A>(y)}; // cell − the run's cell
                    real lo_off[2], hi_off[2];
                    for (int d = 0; d < 2; ++d) {
                        alignas(64) real a[W], z[W];
                        xsimd::select(match, big, off[d]).store_aligned(a);
                        xsimd::select(match, -big, off[d]).store_aligned(z);
                        lo_off[d] = a[0], hi_off[d] = z[0];
                        for (int k = 1; k < W; ++k) lo_off[d] = std::min(lo_off[d], a[k]), hi_off[d] = std::max(hi_off[d], z[k]);
                    }
                    const real yr = y + lo_off[1];
                    if (lo_off[0] == hi_off[0] && lo_off[1] == hi_off[1] && lo_off[0] >= -1 && lo_off[0] <= 1 &&
                        yr >= band_lo && yr <= band_hi) {
                        const std::ptrdiff_t base = next + std::ptrdiff_t(lo_off[0]) + std::ptrdiff_t(lo_off[1]) * sy;
                        simd::static_for<s>([&](auto mc) PMF_LAMBDA_INLINE {
                            constexpr int m = decltype(mc)::value;
                            deposit_row<s, A>(out + base + m * sy, w[0], xsimd::select(match, zero, w[1][m]));
                        });
                    } else {
                        const Batch<A> rest = xsimd::select(match, zero, Batch<A>(real(1)));
                        other(p, f, &rest);
                    }
                    for (int m = 0; m < s; ++m) w[1][m] = xsimd::select(match, w[1][m], zero);
                }
                simd::static_for<s>([&](auto mc) PMF_LAMBDA_INLINE {
                    constexpr int m = decltype(mc)::value;
                    for (int k = 0; k < s; ++k) Q[m][k] = xsimd::fma(w[0][k], w[1][m], Q[m][k]);
                });
                // Mesh row `next` has all its contributions: place it, move the others up.
                simd::scatter_row<s, A, true>(out + next, Q[0]);
                for (int m = 0; m + 1 < s; ++m)
                    for (int k = 0; k < s; ++k) Q[m][k] = Q[m + 1][k];
                for (int k = 0; k < s; ++k) Q[s - 1][k] = Batch<A>(real(0));
                next += sy;
            }
            flush();
        }
    }
    // The last L mod W particles of each row, all components at once.
    for (std::size_t r = 0; r < rows; ++r)
        for (std::size_t p = b + r * L + nbx * W; p < b + (r + 1) * L; ++p) tail(p);
}

/// Deposits particles [b, e) of one tile (slab ≥ 0) or of an untiled set (slab < 0). Particles that
/// left the slab's allowed band are deferred; the first particle outside the domain is reported.
template <class A, class S, int D>
void deposit_range(const P2MContext<D>& c, std::size_t b, std::size_t e, int slab, std::uint8_t* deferred,
                   std::uint32_t& ndeferred, std::size_t& bad) {
    constexpr int W = width<A>;
    const int T = slab_thickness<D>();
    const real band_lo = slab < 0 ? std::numeric_limits<real>::lowest() : real(slab * T - c.halo_cells);
    const real band_hi = slab < 0 ? std::numeric_limits<real>::max() : real((slab + 1) * T - 1 + c.halo_cells);
    auto one = [&](std::size_t p) {
        const ScalarLocation<A, S, D> l(c.geo, c.a.pos, p);
        if (!l.in_domain) {
            bad = bad < p ? bad : p;
        } else if (l.cell[D - 1] < band_lo || l.cell[D - 1] > band_hi) {
            deferred[p] = 1;
            ++ndeferred;
        } else {
            deposit_scalar(c, l, p);
        }
    };
    // One batch of W particles at p, located as l; only the lanes where `keep` is 1 if given. The
    // column sweep hands over batches one component at a time (f ≥ 0): the scalar path then
    // deposits (or defers) only at f ≤ 0.
    auto batch = [&](BatchLocation<A, S, D>& l, std::size_t p, int f, const Batch<A>* keep) PMF_LAMBDA_INLINE {
        typename BatchLocation<A, S, D>::Group g[W];
        int ng = 0;
        const auto each_lane = [&]() {
            alignas(64) real k[W];
            if (keep) keep->store_aligned(k);
            if (f <= 0)
                for (int j = 0; j < W; ++j)
                    if (!keep || k[j] != 0) one(p + j);
        };
        // Two groups one node apart along one axis: one footprint a node longer along it.
        const auto adjacent = [&](const typename BatchLocation<A, S, D>::Group* gr) PMF_LAMBDA_INLINE {
            return with_adjacent_axis<D>(gr, c.a.out.stride, [&](auto ac, const auto& lo, const auto& hi) PMF_LAMBDA_INLINE {
                deposit_adjacent<A, S, D, decltype(ac)::value>(c, l, p, lo.first_node, lo.mask, hi.mask, keep, f);
            });
        };
        const bool lattice = l.in_domain && l.lattice_after_unwrap(c.geo);
        if (!(l.in_domain && l.slow_axis_within(band_lo, band_hi))) {
            each_lane();
        } else if (lattice) {
            deposit_lattice(c, l, p, l.first_node(c.a.out), keep, f);
        } else if ((ng = l.groups(c.a.out, g)) == 2 && adjacent(g)) {
        } else if (ng > 0) {
            for (int k = 0; k < ng; ++k) {
                const Batch<A> m = keep ? g[k].mask * *keep : g[k].mask;
                if (xsimd::any(m != Batch<A>(real(0)))) deposit_lattice(c, l, p, g[k].first_node, &m, f);
            }
        } else {
            each_lane();
        }
    };
    if constexpr (D == 2 && S::support <= 4) {
        const std::size_t L = std::size_t(c.a.grid.n[0]);
        if (slab >= 0 && e > b && (e - b) % L == 0 && L >= std::size_t(W)) {
            // Out of line: the rare batch that breaks a column keeps its registers to itself.
            auto other = [&](std::size_t p, int f, const Batch<A>* keep) __attribute__((noinline)) {
                BatchLocation<A, S, D> l(c.geo, c.a.pos, p);
                batch(l, p, f, keep);
            };
            deposit_columns<A, S>(c, b, e, band_lo, band_hi, other, one);
            return;
        }
    }
    std::size_t p = b;
    for (; p + W <= e; p += W) {
        BatchLocation<A, S, D> l(c.geo, c.a.pos, p);
        batch(l, p, -1, nullptr);
    }
    for (; p < e; ++p) one(p);
}

template <class A, class S, int D>
std::size_t p2m_run(const P2MArgs<D>& a, const P2MScratch& scratch) {
    // Band: a tile's particles may sit up to `halo` cells outside their slab. Two slabs of one
    // colour are one slab apart; with halo = (T − s)/2 their footprints (cells − shift … cells +
    // s − 1 − shift) leave at least one free layer between them, which the full-width row tails of
    // scatter_row may touch (adding zero) without racing with the other slab.
    static_assert(slab_thickness<D>() - S::support >= 2, "slabs too thin for this stencil");
    const P2MContext<D> c{Geometry<D>(a.grid), a, (slab_thickness<D>() - S::support) / 2};
    std::size_t bad = no_particle;
    if (a.tiles.empty()) {
        std::uint32_t none = 0;
        deposit_range<A, S, D>(c, 0, a.count, -1, scratch.deferred, none, bad);
        return bad;
    }
    const std::ptrdiff_t nt = std::ptrdiff_t(a.tiles.size());
#pragma omp parallel reduction(min : bad)
    for (int colour = 0; colour < 2; ++colour) {
#pragma omp for schedule(dynamic, 1)
        for (std::ptrdiff_t t = 0; t < nt; ++t) {
            const TileRange& r = a.tiles[t];
            if ((r.slab & 1) != colour) continue;
            deposit_range<A, S, D>(c, r.begin, r.end, r.slab, scratch.deferred, scratch.tile_deferred[t], bad);
        }
    }
    // Particles that strayed out of their slab's band: serially, in tile order.
    for (std::ptrdiff_t t = 0; t < nt; ++t) {
        if (scratch.tile_deferred[t] == 0) continue;
        for (std::uint32_t p = a.tiles[t].begin; p < a.tiles[t].end; ++p)
            if (scratch.deferred[p]) {
                deposit_scalar(c, ScalarLocation<A, S, D>(c.geo, a.pos, p), p);
                scratch.deferred[p] = 0; // leave the scratch zeroed for the next call
            }
    }
    return bad;
}

// ---------------------------------------------------------------------------------------------- M2P

template <class A, class S, int D>
inline void gather_scalar(const M2PArgs<D>& a, const ScalarLocation<A, S, D>& l, std::size_t p) {
    const std::ptrdiff_t base = l.first_node(a.in);
    const simd::RowVector<S::support, A> wx(l.w[0]);
    for (int f = 0; f < a.ncomp; ++f) {
        const real* in = a.in.comp(f) + base;
        Batch<A> acc(real(0));
        for_each_particle_row(l, a.in, [&](std::ptrdiff_t row, real wr) { wx.gather(in + row, wr, acc); });
        a.out[f][p] = xsimd::hadd(acc);
    }
}

/// Σ over rows of wr · (Σ_k w_x,k · row[k + lane]), k < SX, for one component: the interpolated
/// values of W lattice particles whose first node is `in`; rows(f) calls f(row offset, wr) for each
/// row of the footprint.
///   Unaligned: SX unaligned loads per row, most of them split across cache lines.
///   Aligned (AVX-512, rows of the view 64-byte aligned, `in` R values past a boundary): the row's
///   aligned vectors are loaded once and the windows formed by lane alignment (valignq).
template <class A, int SX, int R, class Rows>
PMF_INLINE Batch<A> gather_rows(const real* in, const Batch<A>* wx, Rows&& rows) {
    constexpr int W = width<A>;
    Batch<A> acc[SX];
    for (int k = 0; k < SX; ++k) acc[k] = Batch<A>(real(0));
    if constexpr (R < 0) {
        rows([&](std::ptrdiff_t row, const Batch<A>& wr) PMF_LAMBDA_INLINE {
            for (int k = 0; k < SX; ++k) acc[k] = xsimd::fma(wr, Batch<A>::load_unaligned(in + row + k), acc[k]);
        });
    } else {
        constexpr int M = (R + SX + W - 2) / W + 1; // aligned vectors under lanes R .. R + SX + W − 2
        const real* const in0 = in - R;
        rows([&](std::ptrdiff_t row, const Batch<A>& wr) PMF_LAMBDA_INLINE {
            Batch<A> v[M];
            for (int m = 0; m < M; ++m) v[m] = Batch<A>::load_aligned(in0 + row + m * W);
            simd::static_for<SX>([&](auto kc) PMF_LAMBDA_INLINE {
                constexpr int k = decltype(kc)::value, q = R + k;
                if constexpr (q % W == 0) acc[k] = xsimd::fma(wr, v[q / W], acc[k]);
                else acc[k] = xsimd::fma(wr, simd::window<q % W, A>(v[q / W], v[q / W + 1]), acc[k]);
            });
        });
    }
    Batch<A> r = wx[0] * acc[0];
    for (int k = 1; k < SX; ++k) r = xsimd::fma(wx[k], acc[k], r);
    return r;
}

/// gather_rows for component f at first node `base`, with the aligned form when the rows allow it.
template <class A, int SX, class D_args, class Rows>
PMF_INLINE Batch<A> gather_at(const D_args& a, bool aligned_rows, int f, std::ptrdiff_t base, const Batch<A>* wx,
                              Rows&& rows) {
    constexpr int W = width<A>;
    const real* const in = a.in.comp(f) + base;
    Batch<A> res;
    if constexpr (simd::is_avx512<A>) {
        if (aligned_rows) {
            const int r = int(reinterpret_cast<std::uintptr_t>(in) / sizeof(real) % W);
            simd::static_for<W>([&](auto rc) PMF_LAMBDA_INLINE {
                if (r == decltype(rc)::value) res = gather_rows<A, SX, decltype(rc)::value>(in, wx, rows);
            });
            return res;
        }
    }
    return gather_rows<A, SX, -1>(in, wx, rows);
}

/// W lattice particles with first node `base`; out[f] = result (mask == nullptr) or += mask · result.
template <class A, class S, int D>
PMF_INLINE void gather_lattice(const M2PArgs<D>& a, const BatchLocation<A, S, D>& l, bool aligned_rows,
                               std::ptrdiff_t base, const std::type_identity_t<Batch<A>>* mask,
                               std::type_identity_t<Batch<A>>* out) {
    for (int f = 0; f < a.ncomp; ++f) {
        prefetch_next_row<S, D, 0>(a.in.comp(f) + base, a.in);
        const Batch<A> res = gather_at<A, S::support>(a, aligned_rows, f, base, l.w[0], [&](auto&& g) PMF_LAMBDA_INLINE {
            for_each_row(l, a.in, g);
        });
        out[f] = mask ? xsimd::fma(*mask, res, out[f]) : res;
    }
}

/// Two lattice groups one node apart along axis `a` (lower group's first node `base`, masks m_lo
/// and m_hi): one footprint s + 1 nodes long along a with the blended weights of deposit_adjacent,
/// where the groups one after the other take two gathers.
template <class A, class S, int D, int a>
PMF_INLINE void gather_adjacent(const M2PArgs<D>& args, const BatchLocation<A, S, D>& l, bool aligned_rows,
                                std::ptrdiff_t base, const Batch<A>& m_lo, const Batch<A>& m_hi,
                                std::type_identity_t<Batch<A>>* out) {
    constexpr int s = S::support;
    Batch<A> u[s + 1];
    blended_weights<A, S, D, a>(l, m_lo, m_hi, u);
    constexpr int ny = D >= 2 ? (a == 1 ? s + 1 : s) : 1, nz = D == 3 ? (a == 2 ? s + 1 : s) : 1;
    const auto rows = [&](auto&& g) PMF_LAMBDA_INLINE {
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j) {
                Batch<A> wr(real(1));
                if constexpr (D >= 2) wr = a == 1 ? u[j] : l.w[1][j];
                if constexpr (D == 3) wr *= a == 2 ? u[k] : l.w[2][k];
                g((D >= 2 ? j * args.in.stride[1] : 0) + (D == 3 ? k * args.in.stride[D - 1] : 0), wr);
            }
    };
    for (int f = 0; f < args.ncomp; ++f) {
        if constexpr (a == 0) out[f] = gather_at<A, s + 1>(args, aligned_rows, f, base, u, rows);
        else out[f] = gather_at<A, s>(args, aligned_rows, f, base, l.w[0], rows);
    }
}

template <class A, class S, int D>
std::size_t m2p_run(const M2PArgs<D>& a) {
    constexpr int W = width<A>;
    const Geometry<D> geo(a.grid);
    // Whole rows and components on 64-byte boundaries (MeshField's layout): aligned gathers.
    bool aligned_rows = a.in.comp_stride % W == 0;
    for (int d = 1; d < D; ++d) aligned_rows = aligned_rows && a.in.stride[d] % W == 0;
    const std::ptrdiff_t nblocks = std::ptrdiff_t((a.count + block_size - 1) / block_size);
    std::size_t bad = no_particle;
#pragma omp parallel for schedule(static) reduction(min : bad)
    for (std::ptrdiff_t blk = 0; blk < nblocks; ++blk) {
        const std::size_t b = std::size_t(blk) * block_size;
        const std::size_t e = a.count < b + block_size ? a.count : b + block_size;
        auto one = [&](std::size_t p) {
            const ScalarLocation<A, S, D> l(geo, a.pos, p);
            if (l.in_domain) gather_scalar(a, l, p);
            else bad = bad < p ? bad : p;
        };
        std::size_t p = b;
        for (; p + W <= e; p += W) {
            BatchLocation<A, S, D> l(geo, a.pos, p);
            // Two groups one node apart along one axis: one footprint a node longer along it.
            const auto adjacent = [&](const typename BatchLocation<A, S, D>::Group* gr, Batch<A>* o) PMF_LAMBDA_INLINE {
                return with_adjacent_axis<D>(gr, a.in.stride, [&](auto ac, const auto& lo, const auto& hi) PMF_LAMBDA_INLINE {
                    gather_adjacent<A, S, D, decltype(ac)::value>(a, l, aligned_rows, lo.first_node, lo.mask, hi.mask, o);
                });
            };
            typename BatchLocation<A, S, D>::Group g[W];
            Batch<A> out[max_fields];
            int ng = 0;
            if (!l.in_domain) {
                for (int k = 0; k < W; ++k) one(p + k);
                continue;
            } else if (l.lattice_after_unwrap(geo)) {
                gather_lattice(a, l, aligned_rows, l.first_node(a.in), nullptr, out);
            } else if ((ng = l.groups(a.in, g)) == 2 && adjacent(g, out)) {
            } else if (ng > 0) {
                for (int f = 0; f < a.ncomp; ++f) out[f] = Batch<A>(real(0));
                for (int k = 0; k < ng; ++k) gather_lattice(a, l, aligned_rows, g[k].first_node, &g[k].mask, out);
            } else {
                for (int k = 0; k < W; ++k) one(p + k);
                continue;
            }
            for (int f = 0; f < a.ncomp; ++f) out[f].store_unaligned(a.out[f] + p);
        }
        for (; p < e; ++p) one(p);
    }
    return bad;
}

} // namespace pm_detail

#define PMF_PM_DEFINE(D)                                                                                     \
    template <Isa I>                                                                                         \
    std::size_t ParticleMeshKernel<I>::p2m(int s, const P2MArgs<D>& a, const P2MScratch& scratch) {          \
        std::size_t bad = no_particle;                                                                       \
        dispatch_stencil_id(s, [&]<class S>() {                                                              \
            bad = pm_detail::p2m_run<typename simd::ArchOf<I>::type, S, D>(a, scratch);                      \
        });                                                                                                  \
        return bad;                                                                                          \
    }                                                                                                        \
    template <Isa I>                                                                                         \
    std::size_t ParticleMeshKernel<I>::m2p(int s, const M2PArgs<D>& a) {                                     \
        std::size_t bad = no_particle;                                                                       \
        dispatch_stencil_id(s, [&]<class S>() { bad = pm_detail::m2p_run<typename simd::ArchOf<I>::type, S, D>(a); }); \
        return bad;                                                                                          \
    }
PMF_PM_DEFINE(1)
PMF_PM_DEFINE(2)
PMF_PM_DEFINE(3)
#undef PMF_PM_DEFINE

} // namespace pmf::kernels
