// BinKeysKernel, templated on the xsimd architecture; instantiated per ISA in kernels/arch/.
#pragma once
#include "kernels/binning_keys.hpp"
#include "kernels/simd.hpp"

#include <limits>

namespace pmf::kernels {

/// Per lane, as pmf::bin_keys: s_d = (x_d − origin_d) · inv_h_d (a subtraction then a product,
/// which no contraction can fuse, so the keys are those of the scalar pass), c_d = trunc(s_d) on
/// [0, n_d), past_end_d above, 0 below and for NaN; key = Σ_d c_d · mult_d, exact in doubles
/// (< 2³²); lanes outside [lo_d, hi_ok_d] get 0 and the first of them is returned. `real` = float
/// takes the scalar pass (its lanes would need widening to the doubles the keys are computed in).
template <Isa I, int D>
std::size_t BinKeysKernel<I, D>::keys(const BinKeyParams<D>& k, const std::array<const real*, D>& pos, std::size_t b,
                                      std::size_t e, std::uint32_t* key) {
    if constexpr (!std::is_same_v<real, double>) {
        return bin_keys<D>(k, pos, b, e, key);
    } else {
        using A = typename simd::ArchOf<I>::type;
        using B = xsimd::batch<double, A>;
        constexpr std::size_t W = B::size;
        constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
        std::size_t bad = none, i = b;
        alignas(64) double lanes[W];
        for (; i + W <= e; i += W) {
            B v(0.0);
            auto ok = v == v;
            for (int d = 0; d < D; ++d) {
                const B x = B::load_unaligned(pos[d] + i);
                ok = ok && x >= B(k.lo[d]) && x <= B(k.hi_ok[d]);
                const B s = (x - B(k.origin[d])) * B(k.inv_h[d]);
                const B c = xsimd::select(
                    s >= B(0.0), xsimd::select(s < B(double(k.n[d])), xsimd::trunc(s), B(double(k.past_end[d]))),
                    B(0.0));
                v = xsimd::fma(c, B(double(k.mult[d])), v);
            }
            if (!xsimd::all(ok)) {
                v = xsimd::select(ok, v, B(0.0));
                if (bad == none) {
                    xsimd::select(ok, B(1.0), B(0.0)).store_aligned(lanes);
                    std::size_t l = 0;
                    while (lanes[l] != 0.0) ++l;
                    bad = i + l;
                }
            }
            v.store_aligned(lanes);
            for (std::size_t l = 0; l < W; ++l) key[i + l] = std::uint32_t(lanes[l]);
        }
        const std::size_t tail = bin_keys<D>(k, pos, i, e, key);
        return bad != none ? bad : tail;
    }
}

} // namespace pmf::kernels
