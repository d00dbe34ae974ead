#include "kernels/binning_keys.hpp"

#include "kernels/isa_dispatch.hpp"

namespace pmf::kernels {

template <int D>
BinKeyPass<D> tuned_bin_keys(Isa isa) {
    return dispatch_isa<BinKeysKernel, D>(isa, []<class K>() -> BinKeyPass<D> { return &K::keys; });
}

template BinKeyPass<1> tuned_bin_keys<1>(Isa);
template BinKeyPass<2> tuned_bin_keys<2>(Isa);
template BinKeyPass<3> tuned_bin_keys<3>(Isa);

} // namespace pmf::kernels
