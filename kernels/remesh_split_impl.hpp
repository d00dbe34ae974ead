// Tuned directional sweeps, templated on the xsimd architecture; instantiated per ISA in
// kernels/arch/. See remesh_split.hpp for the formula and the scheme.
#pragma once
#include "kernels/remesh_split.hpp"
#include "kernels/simd.hpp"
#include "kernels/stencil_dispatch.hpp"

#include <omp.h>

#include <cmath>
#include <cstring>


namespace pmf::kernels {

namespace split_detail {

using simd::Batch;
using simd::width;

/// A line of n nodes deposited into a buffer with a margin of G entries on each side: entry m of
/// lane l (node m − G) at buf[m · lanes + l], m < n + 2G (+ W of slack for full-width stores).
struct Margin {
    int n, G;
    /// Whether `count` entries from entry `first` lie inside the n + 2G (false for a non-finite
    /// cell: its compares fail).
    template <class T>
    PMF_INLINE bool holds(T first, int count) const {
        return first >= T(0) && first + T(count) <= T(n + 2 * G);
    }
};

/// Scalar deposit of particle i of a line (value q, displacement d) into a lane of the buffer;
/// false, depositing nothing, if its footprint leaves the margin (or d is not a number).
template <class A, class S>
inline bool deposit_one(real* buf, int lanes, Margin mg, int i, real d, const real* q, int ncomp,
                        std::ptrdiff_t comp_stride) {
    const int G = mg.G;
    const real t = real(i) + d;
    const real j = std::floor(t + real(cell_offset<S>));
    if (!mg.holds(j - real(S::shift) + real(G), S::support)) return false; // before the cast to int
    real w[S::support];
    S::weights(real(t - j), w);
    const int first = int(j) - S::shift + G;
    for (int c = 0; c < ncomp; ++c) {
        real* b = buf + c * comp_stride;
        for (int k = 0; k < S::support; ++k) b[(first + k) * lanes] += w[k] * q[c];
    }
    return true;
}

/// Where the displacement changes sign inside a batch, its lanes sit in two neighbouring cells:
/// cell c (c − lane along x) is e0 or e0 + 1 for e0 = the first lane's, or e0 − 1 or e0. Returns
/// the lower cell and the mask of the lanes in it, or false (other spreads, or a non-finite δ).
template <class A>
PMF_INLINE bool two_cells(const Batch<A>& e, real e0, real& lower, xsimd::batch_bool<real, A>& in_lower) {
    const auto same = e == Batch<A>(e0), above = e == Batch<A>(e0 + 1), below = e == Batch<A>(e0 - 1);
    if (xsimd::all(same || above)) {
        lower = e0, in_lower = same;
        return true;
    }
    if (xsimd::all(same || below)) {
        lower = e0 - 1, in_lower = below;
        return true;
    }
    return false;
}

/// Particles of a contiguous line (x sweep): SIMD over W consecutive particles. False as soon as
/// a footprint leaves the margin (the buffer is then partly filled). Rows are added with their
/// full-width tail (the buffer's W of slack), so the next batch's load of that segment is served
/// by store-to-load forwarding; the masked tail stalled it once per batch (remesh_split/2d/cic
/// 1.87 → 1.49 ns, 3d/cic 3.55 → 3.20, with two-cell batches as one row of s + 1 weights).
template <class A, class S>
bool x_line(const real* const* q, const real* d, int n, int ncomp, real* buf, std::ptrdiff_t comp_stride, Margin mg) {
    const int G = mg.G;
    constexpr int W = width<A>;
    constexpr int s = S::support;
    const Batch<A> lane = simd::iota<A>();
    xsimd::batch_bool<real, A> lower;
    int i = 0;
    for (; i + W <= n; i += W) {
        const Batch<A> t = lane + Batch<A>(real(i)) + Batch<A>::load_unaligned(d + i);
        const Batch<A> j = xsimd::floor(t + Batch<A>(real(cell_offset<S>)));
        Batch<A> w[s];
        S::weights(Batch<A>(t - j), w);
        const real j0 = simd::first_lane<A>(j);
        if (xsimd::all(j == Batch<A>(j0) + lane) && mg.holds(G + j0 - S::shift, W + s - 1)) {
            for (int c = 0; c < ncomp; ++c) {
                const Batch<A> qv = Batch<A>::load_unaligned(q[c] + i);
                Batch<A> v[s];
                for (int k = 0; k < s; ++k) v[k] = w[k] * qv;
                simd::scatter_row<s, A, true>(buf + c * comp_stride + G + int(j0) - S::shift, v);
            }
        } else if (real e; two_cells<A>(j - lane, j0, e, lower) && mg.holds(G + e - S::shift, W + s)) {
            // Two lattice groups a cell apart: one row of s + 1 weights from the lower cell, each
            // lane's own weights at its own offset (u_k = w_k in the lower group, w_{k−1} above).
            const Batch<A> zero(real(0));
            Batch<A> u[s + 1];
            u[0] = xsimd::select(lower, w[0], zero);
            for (int k = 1; k < s; ++k) u[k] = xsimd::select(lower, w[k], w[k - 1]);
            u[s] = xsimd::select(lower, zero, w[s - 1]);
            for (int c = 0; c < ncomp; ++c) {
                const Batch<A> qv = Batch<A>::load_unaligned(q[c] + i);
                Batch<A> v[s + 1];
                for (int k = 0; k <= s; ++k) v[k] = u[k] * qv;
                simd::scatter_row<s + 1, A, true>(buf + c * comp_stride + G + int(e) - S::shift, v);
            }
        } else {
            for (int l = 0; l < W; ++l) {
                real qs[max_fields];
                for (int c = 0; c < ncomp; ++c) qs[c] = q[c][i + l];
                if (!deposit_one<A, S>(buf, 1, mg, i + l, d[i + l], qs, ncomp, comp_stride)) return false;
            }
        }
    }
    for (; i < n; ++i) {
        real qs[max_fields];
        for (int c = 0; c < ncomp; ++c) qs[c] = q[c][i];
        if (!deposit_one<A, S>(buf, 1, mg, i, d[i], qs, ncomp, comp_stride)) return false;
    }
    return true;
}

/// W neighbouring lines along a strided axis (y or z sweep): SIMD across the lines. Buffer entry m
/// of lane l is buf[m * W + l]. False as soon as a footprint leaves the margin.
///
/// Where all lanes share a cell and the footprints advance node by node (the remeshed lattice),
/// entries first … first + s − 1 of the latest particle wait in s registers, acc_k += w_k q; an
/// entry is added to the buffer once no later footprint starts at or before it. That is one
/// buffer update per node instead of s. A footprint that starts behind the window, or lanes in
/// different cells, are added to the buffer directly (which the window's entries join later).
/// One component at a time: the window takes s registers per component.
///
/// The panel's lines are a mesh row or plane apart, more streams than the hardware prefetcher
/// follows. Node i prefetches into L2 node i of the next panel (next_q, next_d: its first node's
/// offsets from this one's; the next W nodes along x in the lines' order), a whole panel ahead.
/// Against prefetching this panel 16 nodes ahead, which left every panel's first 16 nodes to
/// demand misses: remesh_split/3d/cic 3.33, 3.54 → 2.65, 2.68 ns, 3d/mp4 3.77, 3.99 → 3.08, 3.11,
/// 3d/lambda42 4.69, 4.92 → 4.13, 4.26 (medians of 3, two runs in alternation; 2D unchanged).
template <class A, class S>
bool panel(const real* const* q, std::ptrdiff_t qs, const real* d, std::ptrdiff_t ds, int n, int ncomp,
           real* buf, std::ptrdiff_t comp_stride, Margin mg, std::ptrdiff_t next_q, std::ptrdiff_t next_d) {
    const int G = mg.G;
    constexpr int W = width<A>;
    constexpr int s = S::support;
    for (int c = 0; c < ncomp; ++c) {
        real* const b = buf + c * comp_stride;
        Batch<A> acc[s];
        for (auto& v : acc) v = Batch<A>(real(0));
        int c0 = -1; // buffer entry of acc[0]; −1: no window
        xsimd::batch_bool<real, A> lower;
        const auto add = [&](int m, const Batch<A>& v) PMF_LAMBDA_INLINE {
            (Batch<A>::load_aligned(b + m * W) + v).store_aligned(b + m * W);
        };
        const auto flush = [&]() PMF_LAMBDA_INLINE {
            if (c0 < 0) return;
            for (int k = 0; k < s; ++k) add(c0 + k, acc[k]), acc[k] = Batch<A>(real(0));
            c0 = -1;
        };
        for (int i = 0; i < n; ++i) {
            if (c == 0) __builtin_prefetch(d + next_d + i * ds, 0, 2);
            __builtin_prefetch(q[c] + next_q + i * qs, 0, 2);
            const Batch<A> t = Batch<A>(real(i)) + Batch<A>::load_unaligned(d + i * ds);
            const Batch<A> j = xsimd::floor(t + Batch<A>(real(cell_offset<S>)));
            Batch<A> w[s];
            S::weights(Batch<A>(t - j), w);
            const real j0 = simd::first_lane<A>(j);
            const Batch<A> qv = Batch<A>::load_unaligned(q[c] + i * qs);
            if (xsimd::all(j == Batch<A>(j0)) && mg.holds(j0 - S::shift + G, s)) {
                const int first = int(j0) - S::shift + G;
                if (c0 >= 0 && first < c0) {
                    for (int k = 0; k < s; ++k) add(first + k, w[k] * qv);
                    continue;
                }
                if (c0 < 0 || first - c0 >= s) {
                    flush();
                    c0 = first;
                }
                while (c0 < first) { // entry c0 is complete: add it, slide the window by one
                    add(c0, acc[0]);
                    for (int k = 0; k + 1 < s; ++k) acc[k] = acc[k + 1];
                    acc[s - 1] = Batch<A>(real(0));
                    ++c0;
                }
                for (int k = 0; k < s; ++k) acc[k] = xsimd::fma(w[k], qv, acc[k]);
            } else if (real e; two_cells<A>(j, j0, e, lower) && mg.holds(e - S::shift + G, s + 1)) {
                // Lanes in two neighbouring cells: s + 1 entries from the lower one, each lane's
                // weights placed at its own offset, straight to the buffer (the window joins later).
                const int first = int(e) - S::shift + G;
                const Batch<A> zero(real(0));
                add(first, xsimd::select(lower, w[0], zero) * qv);
                for (int k = 1; k < s; ++k) add(first + k, xsimd::select(lower, w[k], w[k - 1]) * qv);
                add(first + s, xsimd::select(lower, zero, w[s - 1]) * qv);
            } else {
                alignas(64) real dl[W], ql[W];
                Batch<A>::load_unaligned(d + i * ds).store_aligned(dl);
                qv.store_aligned(ql);
                for (int l = 0; l < W; ++l)
                    if (!deposit_one<A, S>(b + l, W, mg, i, dl[l], ql + l, 1, comp_stride)) return false;
            }
        }
        flush();
    }
    return true;
}

/// One lane (a strided line) of a partial panel, scalar.
template <class A, class S>
bool lane_line(const real* const* q, std::ptrdiff_t qs, const real* d, std::ptrdiff_t ds, int n, int ncomp,
               real* buf, int lanes, std::ptrdiff_t comp_stride, Margin mg) {
    for (int i = 0; i < n; ++i) {
        real qv[max_fields];
        for (int c = 0; c < ncomp; ++c) qv[c] = q[c][i * qs];
        if (!deposit_one<A, S>(buf, lanes, mg, i, d[i * ds], qv, ncomp, comp_stride)) return false;
    }
    return true;
}

/// max |δ| over the nl lanes (contiguous) of the n nodes of a line (stride ds), or `nan_value` if
/// some δ is not a number.
template <class A>
real max_abs_displacement(const real* d, std::ptrdiff_t ds, int n, int nl, real nan_value) {
    constexpr int W = width<A>;
    Batch<A> m(real(0));
    auto nan = m != m;
    auto take = [&](const Batch<A>& v) PMF_LAMBDA_INLINE {
        m = xsimd::max(m, xsimd::abs(v));
        nan = nan || xsimd::isnan(v); // v != v is an ordered compare (false for NaN) on AVX-512
    };
    if (nl == W) {
        for (int i = 0; i < n; ++i) take(Batch<A>::load_unaligned(d + i * ds));
    } else if (nl == 1 && ds == 1) {
        int i = 0;
        for (; i + W <= n; i += W) take(Batch<A>::load_unaligned(d + i));
        for (; i < n; ++i) take(Batch<A>(d[i]));
    } else {
        for (int i = 0; i < n; ++i)
            for (int k = 0; k < nl; ++k) take(Batch<A>(d[i * ds + k]));
    }
    if (xsimd::any(nan)) return nan_value;
    alignas(64) real t[W];
    m.store_aligned(t);
    real r = 0;
    for (int l = 0; l < W; ++l) r = t[l] > r ? t[l] : r;
    return r;
}

/// Offsets (in q and in disp) of the first node of line `l` along axis `ax`, lines enumerated over
/// the other axes with x (if not ax) fastest; for ax > 0 and `panels`, x advances by W per line.
template <int D>
struct LineIndex {
    std::array<int, D> count{};
    int ax;
    explicit LineIndex(const std::array<int, D>& n, int axis, int x_step) : ax(axis) {
        for (int d = 0; d < D; ++d) count[d] = d == axis ? 1 : n[d];
        if (axis != 0) count[0] = (n[0] + x_step - 1) / x_step;
    }
    std::ptrdiff_t lines() const {
        std::ptrdiff_t c = 1;
        for (int d = 0; d < D; ++d) c *= count[d];
        return c;
    }
    Index<D> node(std::ptrdiff_t l, int x_step) const {
        Index<D> i{};
        for (int d = 0; d < D; ++d) {
            i[d] = int(l % count[d]);
            l /= count[d];
        }
        if (ax != 0) i[0] *= x_step;
        return i;
    }
};

/// fold_line then the copy to the line (stride qs), in one pass, for a periodic line with G ≤ n:
/// node i = entry i + (i ≥ n − G: entry i − n) + (i < G: entry i + n), added in fold_line's order.
/// lanes is 1 (x line, qs = 1) or W (a panel).
template <class A>
void copy_periodic(const real* buf, int lanes, int n, int G, real* out, std::ptrdiff_t qs) {
    const auto at = [&](int m) { return buf + std::ptrdiff_t(m + G) * lanes; };
    const auto node = [&](int i) PMF_LAMBDA_INLINE {
        if (lanes == 1) {
            real v = *at(i);
            if (i >= n - G) v += *at(i - n);
            if (i < G) v += *at(i + n);
            out[i] = v;
        } else {
            Batch<A> v = Batch<A>::load_aligned(at(i));
            if (i >= n - G) v += Batch<A>::load_aligned(at(i - n));
            if (i < G) v += Batch<A>::load_aligned(at(i + n));
            v.store_unaligned(out + i * qs);
        }
    };
    const int lo = std::min(G, n), hi = std::max(lo, n - G);
    for (int i = 0; i < lo; ++i) node(i);
    if (lanes == 1) {
        std::memcpy(out + lo, at(lo), sizeof(real) * std::size_t(hi - lo));
    } else {
        for (int i = lo; i < hi; ++i) Batch<A>::load_aligned(at(i)).store_unaligned(out + i * qs);
    }
    for (int i = hi; i < n; ++i) node(i);
}

template <class A, class S, int D>
std::size_t sweep_run(const SweepArgs<D>& a, int G_cap, real* scratch, std::size_t per_thread) {
    constexpr int W = width<A>;
    const int ax = a.axis, n = a.q.n[ax], nc = a.ncomp;
    const int lanes = ax == 0 ? 1 : W;
    const LineIndex<D> li(a.q.n, ax, W);
    const std::ptrdiff_t nlines = li.lines();
    const std::ptrdiff_t qs = a.q.stride[ax], ds = a.disp.stride[ax];
    std::size_t bad = ~std::size_t(0);
#pragma omp parallel for schedule(static) reduction(min : bad)
    for (std::ptrdiff_t l = 0; l < nlines; ++l) {
        real* buf = scratch + std::size_t(omp_get_thread_num()) * per_thread;
        const Index<D> first = li.node(l, W);
        const real* q[max_fields];
        for (int c = 0; c < nc; ++c) q[c] = a.q.comp(c) + a.q.offset(first);
        const real* d = a.disp.comp(0) + a.disp.offset(first);
        const int nl = ax == 0 ? 1 : (a.q.n[0] - first[0] < W ? a.q.n[0] - first[0] : W);
        std::ptrdiff_t next_q = 0, next_d = 0;
        if (l + 1 < nlines) {
            const Index<D> nf = li.node(l + 1, W);
            next_q = a.q.offset(nf) - a.q.offset(first), next_d = a.disp.offset(nf) - a.disp.offset(first);
        }
        // Deposit into the buffer with the margin of |δ| ≤ 2 cells (that of one step at a moderate
        // CFL); a line that leaves it is deposited again with the margin its max |δ| asks for
        // (reach + max|δ| + 2). No pass over the displacements first, neither of the field nor of
        // the line.
        int G = std::min(G_cap, reach<S> + 4);
        std::ptrdiff_t comp_stride = 0;
        const auto deposit = [&]() {
            comp_stride = std::ptrdiff_t(n + 2 * G + W) * lanes; // + W: scatter_row slack
            // Aligned vector stores, not a libc call per line; the scratch holds whole vectors
            // past comp_stride · nc.
            for (std::ptrdiff_t k = 0; k < comp_stride * nc; k += W) Batch<A>(real(0)).store_aligned(buf + k);
            const Margin mg{n, G};
            if (ax == 0) return x_line<A, S>(q, d, n, nc, buf, comp_stride, mg);
            if (nl == W) return panel<A, S>(q, qs, d, ds, n, nc, buf, comp_stride, mg, next_q, next_d);
            for (int k = 0; k < nl; ++k) {
                const real* qk[max_fields];
                for (int c = 0; c < nc; ++c) qk[c] = q[c] + k;
                if (!lane_line<A, S>(qk, qs, d + k, ds, n, nc, buf + k, W, comp_stride, mg)) return false;
            }
            return true;
        };
        if (!deposit()) {
            const real dmax = max_abs_displacement<A>(d, ds, n, nl, real(G_cap) * 2);
            G = reach<S> + int(std::ceil(dmax)) + 2;
            if (G > G_cap || !deposit()) {
                bad = bad < std::size_t(l) ? bad : std::size_t(l);
                continue;
            }
        }
        for (int c = 0; c < nc; ++c) {
            real* b = buf + c * comp_stride;
            real* out = a.q.comp(c) + a.q.offset(first);
            if (a.rules[c][0] == Ghost::periodic && G <= n && (ax == 0 || nl == W)) {
                copy_periodic<A>(b, lanes, n, G, out, qs);
                continue;
            }
            fold_line(b, lanes, n, G, a.rules[c][0], a.rules[c][1]);
            if (ax == 0) {
                std::memcpy(out, b + G, sizeof(real) * std::size_t(n)); // qs = 1 along x
            } else if (nl == W) {
                for (int i = 0; i < n; ++i) Batch<A>::load_aligned(b + (i + G) * W).store_unaligned(out + i * qs);
            } else {
                for (int i = 0; i < n; ++i)
                    for (int k = 0; k < nl; ++k) out[i * qs + k] = b[(i + G) * lanes + k];
            }
        }
    }
    return bad;
}

} // namespace split_detail

template <Isa I, int D>
std::size_t SplitRemeshKernel<I, D>::sweep(int s, const SweepArgs<D>& a, int G, real* scratch, std::size_t per) {
    std::size_t bad = ~std::size_t(0);
    dispatch_stencil_id(s, [&]<class S>() { bad = split_detail::sweep_run<typename simd::ArchOf<I>::type, S, D>(a, G, scratch, per); });
    return bad;
}

} // namespace pmf::kernels
