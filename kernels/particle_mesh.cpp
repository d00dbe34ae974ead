#include "kernels/particle_mesh.hpp"

#include "kernels/isa_dispatch.hpp"
#include "kernels/stencil_dispatch.hpp"

#include <vector>

namespace pmf::kernels {

int mesh_ghost_layers(std::string_view stencil, std::string_view where) {
    return dispatch_stencil(stencil, []<class S>() { return reach<S> + 1; }, where);
}

namespace {

template <int D, class V>
void check_mesh(std::string_view stencil, const Grid<D>& g, const V& v, int ncomp, std::string_view where) {
    const int need = mesh_ghost_layers(stencil, where);
    require(v.data != nullptr, where, "mesh view is empty");
    require(ncomp >= 1 && ncomp <= max_fields, where, "ncomp = ", ncomp, " (allowed 1..", max_fields, ")");
    require(v.ncomp >= ncomp, where, "mesh has ", v.ncomp, " components, ", ncomp, " requested");
    for (int d = 0; d < D; ++d)
        require(v.n[d] == g.n[d], where, "mesh axis ", d, " has ", v.n[d], " nodes but the grid has ", g.n[d]);
    require(v.ghost >= need, where, "stencil '", stencil, "' needs ", need, " ghost layers, the mesh has ", v.ghost);
}

} // namespace

template <int D>
void check_args(std::string_view stencil, const P2MArgs<D>& a, std::string_view where) {
    check_mesh(stencil, a.grid, a.out, a.ncomp, where);
    for (int d = 0; d < D; ++d) require(a.count == 0 || a.pos[d], where, "position ", d, " is null");
    for (int c = 0; c < a.ncomp; ++c) require(a.count == 0 || a.values[c], where, "values[", c, "] is null");
    check_tiles(a.tiles, a.count, slab_count(a.grid), std::string(where).c_str());
    std::size_t covered = 0;
    for (const auto& t : a.tiles) covered += t.end - t.begin;
    require(a.tiles.empty() || covered == a.count, where, "tiles cover ", covered, " of ", a.count, " particles");
}

template <int D>
void check_args(std::string_view stencil, const M2PArgs<D>& a, std::string_view where) {
    check_mesh(stencil, a.grid, a.in, a.ncomp, where);
    for (int d = 0; d < D; ++d) require(a.count == 0 || a.pos[d], where, "position ", d, " is null");
    for (int c = 0; c < a.ncomp; ++c) require(a.count == 0 || a.out[c], where, "out[", c, "] is null");
}

namespace {

/// Scratch of p2m kept between calls (per calling thread).
struct Scratch {
    std::vector<std::uint8_t> deferred;
    std::vector<std::uint32_t> tile_deferred;
};
thread_local Scratch t_scratch;

template <int D>
[[noreturn]] void outside(std::string_view where, const Grid<D>& g, const std::type_identity_t<std::array<const real*, D>>& pos,
                          std::size_t p) {
    int axis = 0;
    for (int d = 0; d < D; ++d)
        if (!(pos[d][p] >= real(g.lo[d]) && pos[d][p] <= real(g.hi(d)))) axis = d;
    fail(where, "particle ", p, " has x[", axis, "] = ", pos[axis][p], " outside the ",
         g.periodic[axis] ? "periodic" : "non-periodic", " domain [", g.lo[axis], ", ", g.hi(axis), "]");
}

} // namespace

template <int D>
void p2m(std::string_view stencil, const P2MArgs<D>& a, Isa isa) {
    check_args(stencil, a, "p2m");
    const int id = stencil_id(stencil, "p2m");
    Scratch& s = t_scratch;
    if (s.deferred.size() < a.count) s.deferred.resize(a.count, 0); // kept zero by the kernel
    s.tile_deferred.assign(a.tiles.size(), 0);
    const P2MScratch scratch{s.deferred.data(), s.tile_deferred.data()};
    const std::size_t bad =
        dispatch_isa<P2MKernel, D>(isa, [&]<class K>() { return K::p2m(id, a, scratch); });
    if (bad != no_particle) outside("p2m", a.grid, a.pos, bad);
}
template <int D>
void p2m(std::string_view stencil, const P2MArgs<D>& a) {
    p2m(stencil, a, active_isa());
}
template <int D>
void m2p(std::string_view stencil, const M2PArgs<D>& a, Isa isa) {
    check_args(stencil, a, "m2p");
    const int id = stencil_id(stencil, "m2p");
    const std::size_t bad = dispatch_isa<M2PKernel, D>(isa, [&]<class K>() { return K::m2p(id, a); });
    if (bad != no_particle) outside("m2p", a.grid, a.pos, bad);
}
template <int D>
void m2p(std::string_view stencil, const M2PArgs<D>& a) {
    m2p(stencil, a, active_isa());
}

#define PMF_INSTANTIATE(D)                                                                                   \
    template void check_args<D>(std::string_view, const P2MArgs<D>&, std::string_view);                    \
    template void check_args<D>(std::string_view, const M2PArgs<D>&, std::string_view);                    \
    template void p2m<D>(std::string_view, const P2MArgs<D>&, Isa);                                        \
    template void p2m<D>(std::string_view, const P2MArgs<D>&);                                             \
    template void m2p<D>(std::string_view, const M2PArgs<D>&, Isa);                                        \
    template void m2p<D>(std::string_view, const M2PArgs<D>&);
PMF_INSTANTIATE(1)
PMF_INSTANTIATE(2)
PMF_INSTANTIATE(3)
#undef PMF_INSTANTIATE

} // namespace pmf::kernels
