// Compiled with the AVX-512 flags only (bench/CMakeLists.txt); called after a run-time check. Uses
// no standard-library inline code, which the linker could merge with the plain units' copies.
#include "floor_kernels.hpp"
#include "kernels/simd.hpp"
#include "kernels/stencil.hpp"

namespace pmf::bench::floor {

namespace {

using A = xsimd::avx512bw;
using B = kernels::simd::Batch<A>;
constexpr int W = kernels::simd::width<A>;
using S = kernels::MPrime4;

/// Weights of the batch at p and the first node of its footprint (cells of lane 0 − S::shift).
struct Located {
    B w[3][4];
    std::ptrdiff_t first;
    Located(const Args& a, std::size_t p) {
        int cell[3];
        for (int d = 0; d < 3; ++d) {
            const B x = B::load_aligned(a.pos[d] + p);
            const B j = xsimd::floor(x);
            S::weights(B(x - j), w[d]);
            cell[d] = int(kernels::simd::first_lane<A>(j));
        }
        first = std::ptrdiff_t(cell[0] - S::shift) + std::ptrdiff_t(cell[1] - S::shift) * a.sy +
                std::ptrdiff_t(cell[2] - S::shift) * a.sz;
    }
};

} // namespace

void locate(const Args& a) {
    B acc(real(0));
    for (std::size_t p = 0; p < a.count; p += W) {
        const Located l(a, p);
        for (int k = 0; k < 4; ++k) acc += l.w[0][k] * l.w[1][k] + l.w[2][k] + B(real(l.first));
    }
    *a.sink += xsimd::hadd(acc);
}

void p2m_rows_nostore(const Args& a) {
    B acc[8];
    for (auto& v : acc) v = B(real(0));
    for (std::size_t p = 0; p < a.count; p += W) {
        const Located l(a, p);
        const B q = B::load_aligned(a.q + p);
        for (int k = 0; k < 4; ++k) {
            const B wz = l.w[2][k] * q;
            kernels::simd::static_for<4>([&](auto jc) PMF_LAMBDA_INLINE {
                constexpr int j = decltype(jc)::value;
                const B f = l.w[1][j] * wz;
                B o[2];
                kernels::simd::row_segments_of<4, A>(kernels::simd::terms_scaled<4, A>(l.w[0], f), o);
                acc[2 * j] += o[0];
                acc[2 * j + 1] += o[1];
            });
        }
    }
    B t = acc[0];
    for (int i = 1; i < 8; ++i) t += acc[i];
    *a.sink += xsimd::hadd(t);
}

void p2m_rows(const Args& a, bool mesh_order) {
    for (std::size_t p = 0; p < a.count; p += W) {
        const Located l(a, p);
        const B q = B::load_aligned(a.q + p);
        real* const base = a.mesh[0] + (mesh_order ? l.first : std::ptrdiff_t(p / W % 4) * 2 * W);
        for (int k = 0; k < 4; ++k) {
            const B wz = l.w[2][k] * q;
            for (int j = 0; j < 4; ++j)
                kernels::simd::scatter_row_scaled<4, A, true>(base + (mesh_order ? j * a.sy + k * a.sz : 0), l.w[0],
                                                              B(l.w[1][j] * wz));
        }
    }
}

namespace {

template <bool Windows>
void m2p3(const Args& a, bool mesh_order) {
    for (std::size_t p = 0; p < a.count; p += W) {
        const Located l(a, p);
        // The footprint's first node x0 − 1 (x0 = 8·batch, rows 64-byte aligned) is lane 7 of the
        // aligned vector before x0: R = 7 in gather_rows.
        const std::ptrdiff_t base = mesh_order ? l.first - (W - S::shift) : std::ptrdiff_t(p / W % 4) * 3 * W;
        B acc[3][4];
        for (auto& c : acc)
            for (auto& v : c) v = B(real(0));
        for (int k = 0; k < 4; ++k)
            for (int j = 0; j < 4; ++j) {
                const B wr = l.w[1][j] * l.w[2][k];
                const std::ptrdiff_t row = mesh_order ? j * a.sy + k * a.sz : 0;
                for (int c = 0; c < 3; ++c) {
                    const real* in = a.mesh[c] + base + row;
                    if constexpr (Windows) {
                        const B v0 = B::load_aligned(in), v1 = B::load_aligned(in + W), v2 = B::load_aligned(in + 2 * W);
                        acc[c][0] = xsimd::fma(wr, kernels::simd::window<W - 1, A>(v0, v1), acc[c][0]);
                        acc[c][1] = xsimd::fma(wr, v1, acc[c][1]);
                        acc[c][2] = xsimd::fma(wr, kernels::simd::window<1, A>(v1, v2), acc[c][2]);
                        acc[c][3] = xsimd::fma(wr, kernels::simd::window<2, A>(v1, v2), acc[c][3]);
                    } else {
                        const B v1 = B::load_aligned(in + W);
                        for (int x = 0; x < 4; ++x) acc[c][x] = xsimd::fma(wr, v1, acc[c][x]);
                    }
                }
            }
        for (int c = 0; c < 3; ++c) {
            B r = l.w[0][0] * acc[c][0];
            for (int x = 1; x < 4; ++x) r = xsimd::fma(l.w[0][x], acc[c][x], r);
            r.store_aligned(a.out[c] + p);
        }
    }
}

} // namespace

void m2p3_rows(const Args& a, bool mesh_order, bool windows) {
    if (windows) m2p3<true>(a, mesh_order);
    else m2p3<false>(a, mesh_order);
}

real pipes(int ops, long iterations) {
    if (ops == 0) {
        long x = 0;
        for (long n = 0; n < iterations; ++n) asm volatile("add $1, %0" : "+r"(x));
        return real(x);
    }
    constexpr int chains = 12;
    __m512d f[chains];
    __m512i v[chains];
    const __m512d m = _mm512_set1_pd(1.0000001), c = _mm512_set1_pd(1e-9);
    const __m512i z = _mm512_set1_epi64(3);
    for (int i = 0; i < chains; ++i) f[i] = _mm512_set1_pd(i), v[i] = _mm512_set1_epi64(i);
    for (long n = 0; n < iterations; ++n) {
#pragma GCC unroll 12
        for (int i = 0; i < chains; ++i) {
            if (ops & 1) f[i] = _mm512_fmadd_pd(f[i], m, c);
            if (ops & 2) v[i] = _mm512_alignr_epi64(v[i], z, 7);
        }
    }
    real sum = 0;
    for (int i = 0; i < chains; ++i) sum += _mm512_reduce_add_pd(f[i]) + real(_mm512_reduce_add_epi64(v[i]));
    return sum;
}

} // namespace pmf::bench::floor
