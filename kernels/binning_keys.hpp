// The key pass of Binning::compute in SIMD (engine/binning.hpp): the cell or nearest-node index of
// W particles at once, the same keys as pmf::bin_keys. The plain pass spends about 40 scalar
// instructions a particle in 3D on its compares, casts and branches, most of the first of the
// binning's passes.
#pragma once
#include "engine/binning.hpp"
#include "engine/isa.hpp"

namespace pmf::kernels {

template <Isa I, int D>
struct BinKeysKernel {
    static std::size_t keys(const BinKeyParams<D>& k, const std::array<const real*, D>& pos, std::size_t b,
                            std::size_t e, std::uint32_t* key);
};

/// The SIMD key pass of `isa` (for the binning the tuned P2M and M2P do on unordered sets).
template <int D>
BinKeyPass<D> tuned_bin_keys(Isa isa);

} // namespace pmf::kernels
