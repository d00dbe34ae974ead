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
    /// below lo wraps to cell n − 1, or to cell n for the odd supports, whose cell is the nearest
    /// node) back by ±n next to their neighbours, relative to lane W/2. They then touch ghost
    /// nodes, which M2P reads filled and P2M's caller folds, and the batch is a lattice (or
    /// lattice groups) again. Weights are unchanged (n is an integer). A lane moves only from
    /// cell n − 1 or n to −1 or 0, or from cell 0 to n (a crossing by less than a cell), so its
    /// footprint stays inside the ghost layers (≥ reach + 1). True if it moved a lane.
    bool unwrap(const Geometry<D>& g) {
        auto moved = Batch<A>(real(0)) != Batch<A>(real(0));
        for (int d = 0; d < D; ++d) {
            if (g.period[d] == 0) continue;
            const real n = g.period[d];
            const Batch<A> c = Batch<A>::load_aligned(cell[d]), zero(real(0));
            const Batch<A> rel = c - (d == 0 ? simd::iota<A>() : zero) -
                                 Batch<A>(cell[d][W / 2] - (d == 0 ? real(W / 2) : real(0)));
            // Only to cell −1, 0 or n: the footprint then stays inside ghost ≥ reach + 1.
            const Batch<A> k = xsimd::select((rel > Batch<A>(n / 2)) && (c >= Batch<A>(n - 1)), Batch<A>(-n),
                                             xsimd::select((rel < Batch<A>(-n / 2)) && (c == zero), Batch<A>(n), zero));
            (c + k).store_aligned(cell[d]);
            moved = moved || (k != zero);
        }
        return xsimd::any(moved);
    }
    /// lattice(), after unwrap() if the batch is not one as located and some lane crossed a
    /// periodic seam (the lanes then stay unwrapped, for the band check that follows).
    bool lattice_after_unwrap(const Geometry<D>& g) { return lattice() || (unwrap(g) && lattice()); }

    /// The lanes' cells as a lattice plus a small offset per axis: e_d = cell_d − (d = 0 ? lane : 0)
    /// − min over the lanes, in [0, span_d]. Where the displacement varies inside the batch (it
    /// changes sign, or the Eulerian CFL is several cells, as in a VIC step at Lagrangian CFL ¼)
    /// the lanes are no lattice but their footprints still overlap: they then share one footprint
    /// of s + span_d nodes per axis (spread_weights), instead of going particle by particle.
    struct Spread {
        std::ptrdiff_t first_node = 0; ///< node (min_d e − shift) of the shared footprint
        std::array<int, D> span{};
        Batch<A> e[D];
    };
    /// False if some axis spreads over more than max_span[d] cells.
    template <class V>
    bool spread(const V& v, const std::array<int, D>& max_span, Spread& sp) const {
        sp.first_node = 0;
        for (int d = 0; d < D; ++d) {
            const Batch<A> ed = Batch<A>::load_aligned(cell[d]) - (d == 0 ? simd::iota<A>() : Batch<A>(real(0)));
            const real lo = simd::lane_extreme<false, A>(ed), hi = simd::lane_extreme<true, A>(ed);
            sp.span[d] = int(hi - lo);
            if (sp.span[d] > max_span[d]) return false;
            // Along x the shared footprint starts up to span nodes left of every lane's own (lane
            // 0 in cell 0, lane 2 too): it must stay inside the ghosts, as a lattice's does.
            if (d == 0 && int(lo) - S::shift < -v.ghost) return false;
            sp.e[d] = ed - Batch<A>(lo);
            sp.first_node += std::ptrdiff_t(int(lo) - S::shift) * v.stride[d];
        }
        return true;
    }

    enum class Shape { lattice, spread, neither };
    /// lattice(), else spread(), tried on the cells as located and, if neither holds and some
    /// lanes crossed a periodic seam, once more after unwrap(). A batch that spreads as located
    /// needs no unwrap: its lanes are at most max_span cells apart, which unwrap leaves as they
    /// are on any mesh of at least 2·max_span cells. (Trying the spread before the unwrap saves
    /// the unwrap and a second lattice test on every spread batch.)
    template <class V>
    Shape shape(const Geometry<D>& g, const V& v, const std::array<int, D>& max_span, Spread& sp) {
        if (lattice()) return Shape::lattice;
        if (spread(v, max_span, sp)) return Shape::spread;
        if (!unwrap(g)) return Shape::neither;
        if (lattice()) return Shape::lattice;
        return spread(v, max_span, sp) ? Shape::spread : Shape::neither;
    }
};

/// The s + N weights along one axis of a footprint shared by lanes at offsets e ∈ [0, span], span
/// ≤ N: u_k = w_{k−e} (each lane's own weights at its own offset, zero elsewhere); span = 0 is the
/// lattice, span = 1 two groups one node apart. N is a compile-time bound (the axis' largest
/// spread), so that the zeros are set in registers: with the run-time span as its bound, GCC made
/// the zeroing loop a call to memset, which cost every spread batch a vzeroupper, the spill of its
/// vector registers and the reload of the stencil's constants.
template <class A, int s, int N>
PMF_INLINE void spread_weights(const Batch<A> (&w)[s], const Batch<A>& e, Batch<A>* u) {
    simd::static_for<s + N>([&](auto k) PMF_LAMBDA_INLINE { u[decltype(k)::value] = Batch<A>(real(0)); });
    simd::static_for<N + 1>([&](auto jc) PMF_LAMBDA_INLINE {
        constexpr int j = decltype(jc)::value;
        const auto at = e == Batch<A>(real(j));
        for (int k = 0; k < s; ++k) u[k + j] = xsimd::select(at, w[k], u[k + j]);
    });
}

/// Largest spread along x for stencil support s: the row of W + s + span − 1 nodes must keep the
/// segment count of the lattice row (scatter_row's full-width tail stays where it was, and the
/// footprint inside the slab layout of p2m_run). Along y and z, limited by cost: beyond 2 cells a
/// batch costs more than its particles one by one.
template <int s, class A, int span = 0>
constexpr int max_spread_x_of() {
    if constexpr (span < 2 && simd::row_segments_count<s + span + 1, A> == simd::row_segments_count<s, A>)
        return max_spread_x_of<s, A, span + 1>();
    else
        return span;
}
template <int s, class A>
inline constexpr int max_spread_x = max_spread_x_of<s, A>();
inline constexpr int max_spread_yz = 2;

template <class A, class S, int D>
std::array<int, D> max_spreads() {
    std::array<int, D> m;
    m.fill(max_spread_yz);
    m[0] = max_spread_x<S::support, A>;
    return m;
}

/// Calls f(std::integral_constant<int, span_x>) for the batch's spread along x (≤ max_spread_x).
template <class A, class S, int D, class F>
PMF_INLINE void with_spread_x(const typename BatchLocation<A, S, D>::Spread& sp, F&& f) {
    simd::static_for<max_spread_x<S::support, A> + 1>([&](auto c) PMF_LAMBDA_INLINE {
        if (sp.span[0] == decltype(c)::value) f(c);
    });
}

/// Calls f(row offset, row weight) for the rows of a footprint with per-axis weights uy, uz (nr_y,
/// nr_z of them: ints, or std::integral_constants to unroll); the weights times *q if q is given
/// (P2M's values, one product per z-weight). The strides are read once, before the caller's
/// stores: the compiler cannot prove that the mesh stores leave the view be, and would reload them
/// per row.
template <int D, class A, class V, class NY, class NZ, class F>
PMF_INLINE void for_each_footprint_row(NY nr_y, NZ nr_z, const Batch<A>* uy, const Batch<A>* uz, const V& v,
                                       const Batch<A>* q, F&& f) {
    if constexpr (D == 1) {
        f(std::ptrdiff_t(0), q ? *q : Batch<A>(real(1)));
    } else if constexpr (D == 2) {
        const std::ptrdiff_t sy = v.stride[1];
        simd::repeat(nr_y, [&](int j) PMF_LAMBDA_INLINE { f(j * sy, q ? Batch<A>(uy[j] * *q) : uy[j]); });
    } else {
        const std::ptrdiff_t sy = v.stride[1], sz = v.stride[2];
        simd::repeat(nr_z, [&](int k) PMF_LAMBDA_INLINE {
            const Batch<A> wz = q ? Batch<A>(uz[k] * *q) : uz[k];
            simd::repeat(nr_y, [&](int j) PMF_LAMBDA_INLINE { f(j * sy + k * sz, uy[j] * wz); });
        });
    }
}

/// The (s + span_y)(s + span_z) rows of a spread footprint, with the blended weights uy, uz of
/// spread_weights.
template <int D, class A, class V, class F>
PMF_INLINE void for_each_spread_row(int s, const std::array<int, D>& span, const Batch<A>* uy, const Batch<A>* uz,
                                    const V& v, F&& f, const Batch<A>* q = nullptr) {
    for_each_footprint_row<D, A>(s + (D > 1 ? span[D > 1 ? 1 : 0] : 0), s + (D > 2 ? span[D > 2 ? 2 : 0] : 0), uy, uz,
                                 v, q, f);
}

/// The support^(D-1) rows of a lattice batch; unrolled for P2M on AVX-512 up to M'4 (its row is
/// a short chain of shifts and FMAs ending in stores). M2P keeps the loop over z: its rows hold
/// NC·support accumulators and the fully unrolled form spills them (same-run minima,
/// m2p3/3d/mp4 13.7 → 21.0 ns unrolled); the s rows of one z it takes unrolled (AVX-512, 3D,
/// s ≤ 4: m2p3/3d/mp4 12.02 → 11.30 and 12.13 → 11.42 ns, the release AVX-512 unit compiles in
/// 119 s instead of 108). Unrolled for every stencil and ISA, the SSE2 and AVX2 units took over
/// 30 minutes each to compile with the sanitizers.
template <bool Unroll, class A, class S, int D, class V, class F>
PMF_INLINE void for_each_row(const BatchLocation<A, S, D>& l, const V& v, F&& f, const Batch<A>* q = nullptr) {
    constexpr int s = S::support;
    const Batch<A>*uy = l.w[D > 1 ? 1 : 0], *uz = l.w[D > 2 ? 2 : 0];
    if constexpr (Unroll && simd::is_avx512<A> && s <= 4)
        for_each_footprint_row<D, A>(std::integral_constant<int, s>{}, std::integral_constant<int, s>{}, uy, uz, v, q, f);
    else if constexpr (D == 3 && simd::is_avx512<A> && s <= 4)
        for_each_footprint_row<D, A>(std::integral_constant<int, s>{}, s, uy, uz, v, q, f);
    else
        for_each_footprint_row<D, A>(s, s, uy, uz, v, q, f);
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

/// Offset that makes prefetch_next_row, given a spread footprint's first node, prefetch the row past
/// that footprint (its span_y extra rows in y).
template <int D, class Sp, class V>
PMF_INLINE std::ptrdiff_t spread_rows_past(const Sp& sp, const V& v) {
    if constexpr (D >= 2) return sp.span[1] * v.stride[1];
    else return 0;
}

/// In 3D, prefetches the particle streams of the batch 4 cache lines past p: the positions and the
/// n fields (P2M's values, read; M2P's outputs, for writing). A 3D batch also touches 12 (M2P,
/// three components) or 4 (P2M) lines that prefetch_next_row requests and the rows' own streams,
/// more than the hardware prefetcher follows. bench/ab_compare.sh, minima of 6, both orders:
/// m2p3/3d/mp4 lattice −5 to −9 %, walls −9.5 to −12 %; p2m/3d/mp4 −1.6 to −2.8 %, p2m/3d/cic
/// −5 to −10 %, remesh/3d/mp4 −4 %; m2p/3d/mp4 unchanged. In 2D, m2p3/2d/mp4 was 6–7 % slower
/// with it, so 2D has none.
template <int D, class Field>
PMF_INLINE void prefetch_streams(const std::array<const real*, D>& pos, const std::array<Field*, max_fields>& fields,
                                 int n, std::size_t p) {
    if constexpr (D == 3) {
        constexpr std::size_t ahead = 4 * alignment / sizeof(real);
        constexpr int rw = std::is_const_v<Field> ? 0 : 1;
        for (int d = 0; d < D; ++d) __builtin_prefetch(pos[d] + p + ahead, 0, 3);
        for (int f = 0; f < n; ++f) __builtin_prefetch(fields[f] + p + ahead, rw, 3);
    }
}

/// Where P2M and M2P take a batch in scattered cells lane by lane, each stencil node for the W
/// lanes at once (kernels::m2p_gathers_scattered, p2m_scatters_scattered): AVX-512, double; the
/// bound on the nodes over the components is checked at run time.
template <class A, class S, int D>
inline constexpr bool gathers_scattered = simd::is_avx512<A> && simd::real_is_double<A> &&
                                          stencil_nodes<S, D> <= m2p_gather_nodes;

/// The lanes' first footprint nodes (offsets into a component of v), as 64-bit integers.
template <class A, class S, int D, class V>
PMF_INLINE __m512i first_nodes(const BatchLocation<A, S, D>& l, const V& v) {
    Batch<A> first(real(0)); // exact in double below 2^53
    for (int d = 0; d < D; ++d)
        first = xsimd::fma(Batch<A>::load_aligned(l.cell[d]) - Batch<A>(real(S::shift)), Batch<A>(real(v.stride[d])), first);
    return _mm512_cvttpd_epi64(first);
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
/// scatter_row_scaled with its full-width tail.
template <int S, class A>
PMF_INLINE void deposit_row(real* first, const Batch<A> (&wx)[S], const Batch<A>& wr) {
    simd::scatter_row_scaled<S, A, true>(first, wx, wr);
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
        for_each_row<true>(
            l, c.a.out,
            [&](std::ptrdiff_t row, const Batch<A>& wr) PMF_LAMBDA_INLINE { deposit_row<s, A>(out + row, l.w[0], wr); },
            &q);
    }
}

/// W particles (the lanes where `keep` is 1, if given) sharing a spread footprint: rows of
/// s + SX nodes with the blended weights, as deposit_lattice does for a lattice (SX = 0).
template <class A, class S, int D, int SX>
PMF_INLINE void deposit_spread(const P2MContext<D>& c, const BatchLocation<A, S, D>& l,
                               const typename BatchLocation<A, S, D>::Spread& sp, std::size_t p, const Batch<A>* keep,
                               int only) {
    constexpr int s = S::support, m = max_spread_yz;
    Batch<A> u[D][s + (SX > m ? SX : m)];
    spread_weights<A, s, SX>(l.w[0], sp.e[0], u[0]);
    for (int d = 1; d < D; ++d) spread_weights<A, s, m>(l.w[d], sp.e[d], u[d]);
    Batch<A> ux[s + SX];
    for (int k = 0; k < s + SX; ++k) ux[k] = u[0][k];
    for (int f = only < 0 ? 0 : only; f < (only < 0 ? c.a.ncomp : only + 1); ++f) {
        Batch<A> q = Batch<A>::load_unaligned(c.a.values[f] + p);
        if (keep) q *= *keep;
        real* const out = c.a.out.comp(f) + sp.first_node;
        prefetch_next_row<S, D, 1>(out + spread_rows_past<D>(sp, c.a.out), c.a.out);
        for_each_spread_row<D, A>(
            s, sp.span, u[D > 1 ? 1 : 0], u[D > 2 ? 2 : 0], c.a.out,
            [&](std::ptrdiff_t row, const Batch<A>& wr) PMF_LAMBDA_INLINE { deposit_row<s + SX, A>(out + row, ux, wr); },
            &q);
    }
}

/// W particles in any cells inside the slab's band (a batch that is neither a lattice nor a
/// spread), if no two lanes share their first node: each node of the stencil read for the W lanes
/// by one gather, its contributions added and written back by one scatter,
///   out_f[first_l + i + j·s_y + k·s_z] += q_f[l] w_x,i[l] w_y,j[l] w_z,k[l],
/// node after node (the nodes that two lanes share are then updated by different scatters, in
/// order). False, with nothing written, if two lanes share their first node: the lanes of one
/// scatter would collide.
template <class A, class S, int D>
PMF_INLINE bool deposit_scattered(const P2MContext<D>& c, const BatchLocation<A, S, D>& l, std::size_t p) {
    const __m512i at = first_nodes(l, c.a.out);
    if (_mm512_test_epi64_mask(_mm512_conflict_epi64(at), _mm512_conflict_epi64(at)) != 0) return false;
    for (int f = 0; f < c.a.ncomp; ++f) {
        real* const out = c.a.out.comp(f);
        const Batch<A> q = Batch<A>::load_unaligned(c.a.values[f] + p);
        for_each_row<false>(
            l, c.a.out,
            [&](std::ptrdiff_t row, const Batch<A>& wr) PMF_LAMBDA_INLINE { // wr: w_y,j·w_z,k·q
                simd::static_for<S::support>([&](auto ic) PMF_LAMBDA_INLINE {
                    constexpr int i = decltype(ic)::value;
                    const __m512i node = _mm512_add_epi64(at, _mm512_set1_epi64(std::int64_t(row + i)));
                    const Batch<A> v = _mm512_i64gather_pd(node, out, sizeof(real));
                    _mm512_i64scatter_pd(out, node, xsimd::fma(l.w[0][i], wr, v), sizeof(real));
                });
            },
            &q);
    }
    return true;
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
                   std::uint32_t& ndeferred, std::size_t& bad, std::size_t& one_by_one) {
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
        const auto each_lane = [&]() {
            alignas(64) real k[W] = {};
            if (keep) keep->store_aligned(k);
            if (f <= 0)
                for (int j = 0; j < W; ++j)
                    if (!keep || k[j] != 0) {
                        one(p + j);
                        ++one_by_one;
                    }
        };
        using Shape = typename BatchLocation<A, S, D>::Shape;
        typename BatchLocation<A, S, D>::Spread sp;
        // The band on the cells as shape() leaves them (unwrapped where it had to).
        const Shape shape = l.in_domain ? l.shape(c.geo, c.a.out, max_spreads<A, S, D>(), sp) : Shape::neither;
        if (!(l.in_domain && l.slow_axis_within(band_lo, band_hi))) {
            each_lane();
        } else if (shape == Shape::lattice) {
            deposit_lattice(c, l, p, l.first_node(c.a.out), keep, f);
        } else if (shape == Shape::spread) {
            with_spread_x<A, S, D>(sp, [&](auto sx) PMF_LAMBDA_INLINE {
                deposit_spread<A, S, D, decltype(sx)::value>(c, l, sp, p, keep, f);
            });
        } else if constexpr (gathers_scattered<A, S, D>) {
            if (keep || f >= 0 || c.a.ncomp * stencil_nodes<S, D> > p2m_scatter_nodes || !deposit_scattered(c, l, p))
                each_lane();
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
            deposit_columns<A, S>(c, b, e, band_lo, band_hi, other, [&](std::size_t p) {
                one(p);
                ++one_by_one;
            });
            return;
        }
    }
    // Batches from b, or row by row where the tile is whole rows of lattice_row_length.
    const std::size_t L = lattice_row_length(c.a.grid, c.a.count, W);
    const std::size_t seg = L && b % L == 0 && (e - b) % L == 0 ? L : e - b;
    for (std::size_t r = b; r < e; r += seg) {
        std::size_t p = r;
        for (; p + W <= r + seg; p += W) {
            prefetch_streams<D>(c.a.pos, c.a.values, c.a.ncomp, p);
            BatchLocation<A, S, D> l(c.geo, c.a.pos, p);
            batch(l, p, -1, nullptr);
        }
        one_by_one += r + seg - p;
        for (; p < r + seg; ++p) one(p);
    }
}

/// The tiles in two colours (OpenMP), then the particles that strayed out of their slab's band,
/// serially in tile order.
template <class A, class S, int D>
void p2m_tiles(const P2MContext<D>& c, const P2MScratch& scratch, std::size_t& bad, std::size_t& one_by_one) {
    const auto& a = c.a;
    const std::ptrdiff_t nt = std::ptrdiff_t(a.tiles.size());
#pragma omp parallel reduction(min : bad) reduction(+ : one_by_one)
    for (int colour = 0; colour < 2; ++colour) {
#pragma omp for schedule(dynamic, 1)
        for (std::ptrdiff_t t = 0; t < nt; ++t) {
            const TileRange& r = a.tiles[t];
            if ((r.slab & 1) != colour) continue;
            deposit_range<A, S, D>(c, r.begin, r.end, r.slab, scratch.deferred, scratch.tile_deferred[t], bad,
                                   one_by_one);
        }
    }
    for (std::ptrdiff_t t = 0; t < nt; ++t) {
        if (scratch.tile_deferred[t] == 0) continue;
        for (std::uint32_t p = a.tiles[t].begin; p < a.tiles[t].end; ++p)
            if (scratch.deferred[p]) {
                deposit_scalar(c, ScalarLocation<A, S, D>(c.geo, a.pos, p), p);
                scratch.deferred[p] = 0; // leave the scratch zeroed for the next call
            }
    }
}

template <class A, class S, int D>
std::size_t p2m_run(const P2MArgs<D>& a, const P2MScratch& scratch) {
    // Band: a tile's particles may sit up to `halo` cells outside their slab. Two slabs of one
    // colour are one slab apart; with halo = (T − s)/2 their footprints (cells − shift … cells +
    // s − 1 − shift) leave at least one free layer between them, which the full-width row tails of
    // scatter_row may touch (adding zero) without racing with the other slab.
    static_assert(slab_thickness<D>() - S::support >= 2, "slabs too thin for this stencil");
    const P2MContext<D> c{Geometry<D>(a.grid), a, (slab_thickness<D>() - S::support) / 2};
    // one_by_one counts the deferred particles where they were deferred (deposit_range's scalar path).
    std::size_t bad = no_particle, one_by_one = 0;
    if (a.tiles.empty()) {
        std::uint32_t none = 0;
        deposit_range<A, S, D>(c, 0, a.count, -1, scratch.deferred, none, bad, one_by_one);
    } else {
        p2m_tiles<A, S, D>(c, scratch, bad, one_by_one);
    }
    if (a.one_by_one) *a.one_by_one = one_by_one;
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

/// Σ over rows of wr · (Σ_k w_x,k · row[k + lane]), k < SX, for NC components at once (they share
/// the rows, their weights and the alignment): the interpolated values of W lattice particles whose
/// first node is in[c], stored at res[c] + p; rows(f) calls f(row offset, wr) for each row of the
/// footprint.
///   Unaligned: SX unaligned loads per row, most of them split across cache lines.
///   Aligned (AVX-512, rows of the view 64-byte aligned, in[c] R values past a boundary): the row's
///   aligned vectors are loaded once and the windows formed by lane alignment (valignq).
template <class A, int SX, int R, int NC, class Rows>
PMF_INLINE void gather_rows(const real* const* in, const Batch<A>* wx, Rows&& rows, real* const* res, std::size_t p) {
    constexpr int W = width<A>;
    Batch<A> acc[NC][SX];
    for (auto& a : acc)
        for (auto& v : a) v = Batch<A>(real(0));
    if constexpr (R < 0) {
        rows([&](std::ptrdiff_t row, const Batch<A>& wr) PMF_LAMBDA_INLINE {
            for (int c = 0; c < NC; ++c)
                for (int k = 0; k < SX; ++k) acc[c][k] = xsimd::fma(wr, Batch<A>::load_unaligned(in[c] + row + k), acc[c][k]);
        });
    } else {
        constexpr int M = (R + SX + W - 2) / W + 1; // aligned vectors under lanes R .. R + SX + W − 2
        rows([&](std::ptrdiff_t row, const Batch<A>& wr) PMF_LAMBDA_INLINE {
            for (int c = 0; c < NC; ++c) {
                const real* const in0 = in[c] - R + row;
                Batch<A> v[M];
                for (int m = 0; m < M; ++m) v[m] = Batch<A>::load_aligned(in0 + m * W);
                simd::static_for<SX>([&](auto kc) PMF_LAMBDA_INLINE {
                    constexpr int k = decltype(kc)::value, q = R + k;
                    if constexpr (q % W == 0) acc[c][k] = xsimd::fma(wr, v[q / W], acc[c][k]);
                    else acc[c][k] = xsimd::fma(wr, simd::window<q % W, A>(v[q / W], v[q / W + 1]), acc[c][k]);
                });
            }
        });
    }
    for (int c = 0; c < NC; ++c) {
        Batch<A> r = wx[0] * acc[c][0];
        for (int k = 1; k < SX; ++k) r = xsimd::fma(wx[k], acc[c][k], r);
        r.store_unaligned(res[c] + p);
    }
}

/// out[f] for every component: gather_rows at first node `base`, three components per sweep over
/// the rows where the accumulators fit the registers (the row weights are then formed once for the
/// three), with the aligned form when the rows allow it.
template <class A, int SX, int D, class Rows>
PMF_INLINE void gather_at(const M2PArgs<D>& a, bool aligned_rows, std::ptrdiff_t base, const Batch<A>* wx, Rows&& rows,
                          std::size_t p) {
    constexpr int W = width<A>;
    const auto sweep = [&]<int NC>(std::integral_constant<int, NC>, int f) PMF_LAMBDA_INLINE {
        const real* in[NC];
        for (int c = 0; c < NC; ++c) in[c] = a.in.comp(f + c) + base;
        if constexpr (simd::is_avx512<A>) {
            if (aligned_rows) {
                const int r = int(reinterpret_cast<std::uintptr_t>(in[0]) / sizeof(real) % W);
                simd::static_for<W>([&](auto rc) PMF_LAMBDA_INLINE {
                    if (r == decltype(rc)::value) gather_rows<A, SX, decltype(rc)::value, NC>(in, wx, rows, a.out.data() + f, p);
                });
                return;
            }
        }
        gather_rows<A, SX, -1, NC>(in, wx, rows, a.out.data() + f, p);
    };
    int f = 0;
    // Where 3 SX accumulators and a row's windows fit the registers and the rows are many enough
    // to pay for it (same-run minima, AVX-512, m2p3: 3D M'4 14.5 → 12.2 ns, 3D Λ4,2 33.8 → 30.6;
    // 2D Λ4,2 5.8 → 6.6, so not there).
    if constexpr (SX <= (D == 3 ? 6 : 5))
        for (; f + 3 <= a.ncomp; f += 3) sweep(std::integral_constant<int, 3>{}, f);
    for (; f < a.ncomp; ++f) sweep(std::integral_constant<int, 1>{}, f);
}

/// W lattice particles with first node `base`: out[f] = the interpolated values.
template <class A, class S, int D>
PMF_INLINE void gather_lattice(const M2PArgs<D>& a, const BatchLocation<A, S, D>& l, bool aligned_rows,
                               std::ptrdiff_t base, std::size_t p) {
    for (int f = 0; f < a.ncomp; ++f) prefetch_next_row<S, D, 0>(a.in.comp(f) + base, a.in);
    gather_at<A, S::support>(a, aligned_rows, base, l.w[0], [&](auto&& g) PMF_LAMBDA_INLINE { for_each_row<false>(l, a.in, g); },
                             p);
}

/// W particles sharing a spread footprint (BatchLocation::spread): gather_rows over rows of s + SX
/// nodes with the blended weights, as gather_lattice does for a lattice (SX = 0).
template <class A, class S, int D, int SX>
PMF_INLINE void gather_spread(const M2PArgs<D>& args, const BatchLocation<A, S, D>& l, bool aligned_rows,
                              const typename BatchLocation<A, S, D>::Spread& sp, std::size_t p) {
    constexpr int s = S::support, m = max_spread_yz;
    Batch<A> u[D][s + (SX > m ? SX : m)];
    spread_weights<A, s, SX>(l.w[0], sp.e[0], u[0]);
    for (int d = 1; d < D; ++d) spread_weights<A, s, m>(l.w[d], sp.e[d], u[d]);
    const auto rows = [&](auto&& g) PMF_LAMBDA_INLINE {
        for_each_spread_row<D, A>(s, sp.span, u[D > 1 ? 1 : 0], u[D > 2 ? 2 : 0], args.in, g);
    };
    for (int f = 0; f < args.ncomp; ++f)
        prefetch_next_row<S, D, 0>(args.in.comp(f) + sp.first_node + spread_rows_past<D>(sp, args.in), args.in);
    gather_at<A, s + SX>(args, aligned_rows, sp.first_node, u[0], rows, p);
}

/// W particles in any cells inside the domain (a batch that is neither a lattice nor a spread):
/// each node of the stencil gathered for the W lanes at once (vgatherqpd),
///   out_f[l] = Σ_{k,j} w_y,j[l] w_z,k[l] Σ_i w_x,i[l] · in_f[first_l + i + j·s_y + k·s_z],
/// where the scalar path takes the particles one by one (a row load, a horizontal add and a store
/// each).
template <class A, class S, int D>
PMF_INLINE void gather_scattered(const M2PArgs<D>& a, const BatchLocation<A, S, D>& l, std::size_t p) {
    const __m512i at = first_nodes(l, a.in);
    for (int f = 0; f < a.ncomp; ++f) {
        const real* const in = a.in.comp(f);
        Batch<A> acc(real(0));
        for_each_row<false>(l, a.in, [&](std::ptrdiff_t row, const Batch<A>& wr) PMF_LAMBDA_INLINE {
            Batch<A> r(real(0));
            simd::static_for<S::support>([&](auto ic) PMF_LAMBDA_INLINE {
                constexpr int i = decltype(ic)::value;
                const __m512i node = _mm512_add_epi64(at, _mm512_set1_epi64(std::int64_t(row + i)));
                r = xsimd::fma(l.w[0][i], Batch<A>(_mm512_i64gather_pd(node, in, sizeof(real))), r);
            });
            acc = xsimd::fma(wr, r, acc);
        });
        acc.store_unaligned(a.out[f] + p);
    }
}

template <class A, class S, int D>
std::size_t m2p_run(const M2PArgs<D>& a) {
    constexpr int W = width<A>;
    const Geometry<D> geo(a.grid);
    // Whole rows and components on 64-byte boundaries (MeshField's layout): aligned gathers.
    bool aligned_rows = a.in.comp_stride % W == 0;
    for (int d = 1; d < D; ++d) aligned_rows = aligned_rows && a.in.stride[d] % W == 0;
    // Blocks of block_size, or the rows of lattice_row_length.
    const std::size_t row = lattice_row_length(a.grid, a.count, W), seg = row ? row : block_size;
    const std::ptrdiff_t nseg = std::ptrdiff_t((a.count + seg - 1) / seg);
    std::size_t bad = no_particle, one_by_one = 0;
#pragma omp parallel for schedule(static) reduction(min : bad) reduction(+ : one_by_one)
    for (std::ptrdiff_t blk = 0; blk < nseg; ++blk) {
        const std::size_t b = std::size_t(blk) * seg;
        const std::size_t e = a.count < b + seg ? a.count : b + seg;
        auto one = [&](std::size_t p) {
            const ScalarLocation<A, S, D> l(geo, a.pos, p);
            if (l.in_domain) gather_scalar(a, l, p);
            else bad = bad < p ? bad : p;
        };
        std::size_t p = b;
        for (; p + W <= e; p += W) {
            prefetch_streams<D>(a.pos, a.out, a.ncomp, p);
            BatchLocation<A, S, D> l(geo, a.pos, p);
            using Shape = typename BatchLocation<A, S, D>::Shape;
            typename BatchLocation<A, S, D>::Spread sp;
            const Shape shape = l.in_domain ? l.shape(geo, a.in, max_spreads<A, S, D>(), sp) : Shape::neither;
            if (shape == Shape::lattice) {
                gather_lattice(a, l, aligned_rows, l.first_node(a.in), p);
            } else if (shape == Shape::spread) {
                with_spread_x<A, S, D>(sp, [&](auto sx) PMF_LAMBDA_INLINE {
                    gather_spread<A, S, D, decltype(sx)::value>(a, l, aligned_rows, sp, p);
                });
            } else if (gathers_scattered<A, S, D> && l.in_domain && a.ncomp * stencil_nodes<S, D> <= m2p_gather_nodes) {
                if constexpr (gathers_scattered<A, S, D>) gather_scattered(a, l, p);
            } else {
                for (int k = 0; k < W; ++k) one(p + k);
                one_by_one += W;
            }
        }
        one_by_one += e - p;
        for (; p < e; ++p) one(p);
    }
    if (a.one_by_one) *a.one_by_one = one_by_one;
    return bad;
}

} // namespace pm_detail

template <Isa I, int D>
std::size_t P2MKernel<I, D>::p2m(int s, const P2MArgs<D>& a, const P2MScratch& scratch) {
    std::size_t bad = no_particle;
    dispatch_stencil_id(s, [&]<class S>() { bad = pm_detail::p2m_run<typename simd::ArchOf<I>::type, S, D>(a, scratch); });
    return bad;
}
template <Isa I, int D>
std::size_t M2PKernel<I, D>::m2p(int s, const M2PArgs<D>& a) {
    std::size_t bad = no_particle;
    dispatch_stencil_id(s, [&]<class S>() { bad = pm_detail::m2p_run<typename simd::ArchOf<I>::type, S, D>(a); });
    return bad;
}

} // namespace pmf::kernels
