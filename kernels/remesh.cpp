#include "kernels/remesh.hpp"

#include <algorithm>
#include <cmath>

namespace pmf::kernels {

namespace {

/// Calls f(row pointer offset, row index j (2D) / (j,k) (3D) flattened, first x) for the rows of slab s.
template <int D, class F>
void for_each_row_of_slab(const MeshView<D>& m, int s, F&& f) {
    const int T = slab_thickness<D>();
    const int z0 = s * T, z1 = std::min(m.n[D - 1], (s + 1) * T);
    if constexpr (D == 1) {
        f(std::ptrdiff_t(0), z0, z1 - z0, Index<1>{0});
    } else if constexpr (D == 2) {
        for (int j = z0; j < z1; ++j) f(j * m.stride[1], 0, m.n[0], Index<2>{0, j});
    } else {
        for (int k = z0; k < z1; ++k)
            for (int j = 0; j < m.n[1]; ++j) f(j * m.stride[1] + k * m.stride[2], 0, m.n[0], Index<3>{0, j, k});
    }
}

template <int D>
bool kept(const MeshView<D>& m, int ncomp, std::ptrdiff_t o, std::optional<real> threshold) {
    if (!threshold) return true;
    for (int c = 0; c < ncomp; ++c)
        if (std::abs(m.comp(c)[o]) > *threshold) return true;
    return false;
}

} // namespace

template <int D>
std::vector<std::uint32_t> count_kept_nodes(const MeshView<D>& m, int ncomp, std::optional<real> threshold) {
    const int slabs = (m.n[D - 1] + slab_thickness<D>() - 1) / slab_thickness<D>();
    std::vector<std::uint32_t> counts(slabs, 0);
#pragma omp parallel for schedule(static)
    for (int s = 0; s < slabs; ++s) {
        std::uint32_t n = 0;
        for_each_row_of_slab(m, s, [&](std::ptrdiff_t row, int x0, int nx, const Index<D>&) {
            if (!threshold) {
                n += std::uint32_t(nx);
                return;
            }
            for (int i = 0; i < nx; ++i) n += kept(m, ncomp, row + x0 + i, threshold);
        });
        counts[s] = n;
    }
    return counts;
}

template <int D>
void nodes_to_particles(const Grid<D>& grid, const MeshView<D>& m, int ncomp, std::optional<real> threshold,
                        std::span<const std::uint32_t> counts, const std::type_identity_t<std::array<real*, D>>& pos,
                        const std::array<real*, max_fields>& values, std::vector<TileRange>& tiles,
                        RemeshReport& report) {
    const int slabs = int(counts.size());
    std::vector<std::uint32_t> start(slabs + 1, 0);
    for (int s = 0; s < slabs; ++s) start[s + 1] = start[s] + counts[s];
    tiles.clear();
    for (int s = 0; s < slabs; ++s)
        if (counts[s]) tiles.push_back({start[s], start[s + 1], s});
    std::vector<std::array<double, max_fields>> dropped(slabs);
#pragma omp parallel for schedule(static)
    for (int s = 0; s < slabs; ++s) {
        std::uint32_t p = start[s];
        std::array<double, max_fields> drop{};
        for_each_row_of_slab(m, s, [&](std::ptrdiff_t row, int x0, int nx, const Index<D>& first) {
            if (!threshold) { // every node: the row's values as they are, its positions by rows
                real* const px = pos[0] + p;
                for (int i = 0; i < nx; ++i) px[i] = real(grid.x(0, first[0] + x0 + i));
                for (int d = 1; d < D; ++d) std::fill_n(pos[d] + p, nx, real(grid.x(d, first[d])));
                for (int c = 0; c < ncomp; ++c) std::copy_n(m.comp(c) + row + x0, nx, values[c] + p);
                p += std::uint32_t(nx);
                return;
            }
            for (int i = 0; i < nx; ++i) {
                const std::ptrdiff_t o = row + x0 + i;
                if (!kept(m, ncomp, o, threshold)) {
                    for (int c = 0; c < ncomp; ++c) drop[c] += m.comp(c)[o];
                    continue;
                }
                pos[0][p] = real(grid.x(0, first[0] + x0 + i));
                for (int d = 1; d < D; ++d) pos[d][p] = real(grid.x(d, first[d]));
                for (int c = 0; c < ncomp; ++c) values[c][p] = m.comp(c)[o];
                ++p;
            }
        });
        dropped[s] = drop;
    }
    report.after = start[slabs];
    for (int s = 0; s < slabs; ++s)
        for (int c = 0; c < ncomp; ++c) report.dropped[c] += dropped[s][c];
}

#define PMF_INSTANTIATE(D)                                                                                   \
    template std::vector<std::uint32_t> count_kept_nodes<D>(const MeshView<D>&, int, std::optional<real>); \
    template void nodes_to_particles<D>(const Grid<D>&, const MeshView<D>&, int, std::optional<real>,       \
                                        std::span<const std::uint32_t>, const std::array<real*, D>&,         \
                                        const std::array<real*, max_fields>&, std::vector<TileRange>&,       \
                                        RemeshReport&);
PMF_INSTANTIATE(1)
PMF_INSTANTIATE(2)
PMF_INSTANTIATE(3)
#undef PMF_INSTANTIATE

} // namespace pmf::kernels
