#include "engine/binning.hpp"

#include "engine/error.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pmf {

template <int D>
std::size_t bin_keys(const BinKeyParams<D>& k, const std::array<const real*, D>& pos, std::size_t b, std::size_t e,
                     std::uint32_t* key) {
    std::size_t bad = std::numeric_limits<std::size_t>::max();
    for (std::size_t i = b; i < e; ++i) {
        std::uint32_t v = 0;
        bool ok = true;
        for (int d = 0; d < D; ++d) {
            const double x = pos[d][i];
            ok = ok && x >= k.lo[d] && x <= k.hi_ok[d]; // NaN fails too
            v += std::uint32_t(axis_cell((x - k.origin[d]) * k.inv_h[d], k.n[d], k.past_end[d])) * k.mult[d];
        }
        if (!ok) {
            if (bad > i) bad = i;
            v = 0;
        }
        key[i] = v;
    }
    return bad;
}

template <int D>
BinKeyParams<D> Binning<D>::key_params(const Grid<D>& grid, Key by) {
    BinKeyParams<D> kp;
    std::uint32_t m = 1;
    for (int d = 0; d < D; ++d) {
        kp.n[d] = grid.n[d];
        kp.past_end[d] = by == Key::nearest_node && grid.periodic[d] ? 0 : grid.n[d] - 1;
        kp.lo[d] = double(real(grid.lo[d])); // the domain as the kernels check it, in `real`
        kp.origin[d] = by == Key::nearest_node ? kp.lo[d] - 0.5 * grid.h[d] : kp.lo[d];
        kp.inv_h[d] = 1.0 / grid.h[d];
        kp.hi_ok[d] = double(real(grid.hi(d)));
        kp.mult[d] = m;
        m *= std::uint32_t(grid.n[d]);
    }
    return kp;
}

template <int D>
void Binning<D>::compute(const Grid<D>& grid, const std::array<const real*, D>& pos, std::size_t count,
                         std::string_view where, Key by, BinKeyPass<D> keys) {
    require(count < std::numeric_limits<std::uint32_t>::max(), where, "too many particles to bin: ", count);
    std::size_t ncells = grid.nodes();
    require(ncells < std::numeric_limits<std::uint32_t>::max(), where, "too many cells to bin: ", ncells);
    const int nt = omp_get_max_threads();
    // Two stable counting sorts: by bucket (bucket_cells consecutive cells), then, bucket by
    // bucket, by cell. Each pass writes to few places at a time: the first to one stream per
    // bucket, the second inside its bucket's range, with a histogram of bucket_cells counters in
    // L2. One sort over all cells, with a histogram per thread of every cell, had its counters
    // and writes random over 8 MiB each: sort/3d/cells/simd/shuffled 25.4–26.7 → 21.5–21.8 ns
    // (bench/ab_compare.sh '^sort/' with bench_kernels built at 3b20b12 and at e77a7f3, minima
    // of 3, both orders; the lattice sets +3 to +4 %).
    const std::size_t nbuckets = (ncells + bucket_cells - 1) / bucket_cells;
    m_key.resize(count);
    m_perm_formed = false;
    m_bucket_key.resize(count);
    m_bucket_index.resize(count);
    m_bucket_pos.resize(count);
    m_from_bucket.resize(count);
    m_cell_start.resize(ncells + 1);
    const std::size_t row = (nbuckets + 15) / 16 * 16; // each thread's counts on their own cache lines
    m_counts.assign(std::size_t(nt) * row, 0);
    m_local.resize(std::size_t(nt) * bucket_cells);

    const BinKeyParams<D> kp = key_params(grid, by);
    if (!keys) keys = &bin_keys<D>;
    constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
    std::vector<std::size_t> bad(nt, none);

    // nt chunks of the particles, whatever team the runtime gives (a call inside a parallel
    // region runs on one thread: each thread of the team takes every team-size-th chunk). The
    // keys of a block, then its counts per bucket, while the block's keys are in L1.
#pragma omp parallel num_threads(nt)
    for (int t = omp_get_thread_num(); t < nt; t += omp_get_num_threads()) {
        constexpr std::size_t block = 2048;
        const std::size_t b = count * t / nt, e = count * (t + 1) / nt;
        std::uint32_t* cnt = m_counts.data() + std::size_t(t) * row;
        for (std::size_t i0 = b; i0 < e; i0 += block) {
            const std::size_t i1 = std::min(e, i0 + block);
            const std::size_t first = keys(kp, pos, i0, i1, m_key.data());
            if (bad[t] == none) bad[t] = first;
            for (std::size_t i = i0; i < i1; ++i) ++cnt[m_key[i] / bucket_cells];
        }
    }
    const std::size_t first_bad = *std::min_element(bad.begin(), bad.end());
    if (first_bad != none) {
        for (int d = 0; d < D; ++d) {
            const double x = pos[d][first_bad];
            if (!(x >= kp.lo[d] && x <= kp.hi_ok[d]))
                fail(where, "particle ", first_bad, " has x[", d, "] = ", x, " outside the ",
                     grid.periodic[d] ? "periodic" : "non-periodic", " domain [", kp.lo[d], ", ", kp.hi_ok[d], "]");
        }
    }

    // Exclusive scan in (bucket, thread) order: each thread's write offset per bucket, and where
    // each bucket starts.
    m_bucket_start.resize(nbuckets + 1);
    std::uint32_t run = 0;
    for (std::size_t k = 0; k < nbuckets; ++k) {
        m_bucket_start[k] = run;
        for (int u = 0; u < nt; ++u) {
            std::uint32_t& c = m_counts[std::size_t(u) * row + k];
            const std::uint32_t n = c;
            c = run;
            run += n;
        }
    }
    m_bucket_start[nbuckets] = run;

#pragma omp parallel num_threads(nt)
    for (int t = omp_get_thread_num(); t < nt; t += omp_get_num_threads()) {
        const std::size_t b = count * t / nt, e = count * (t + 1) / nt;
        std::uint32_t* off = m_counts.data() + std::size_t(t) * row;
        for (std::size_t i = b; i < e; ++i) {
            const std::uint32_t key = m_key[i], at = off[key / bucket_cells]++;
            m_bucket_key[at] = key;
            m_bucket_index[at] = std::uint32_t(i);
            m_bucket_pos[i] = at;
        }
    }

    // Bucket by bucket (each one's result independent of who sorts it): counts per cell, their
    // scan into cell_start, and the stable scatter into the bucket's range of the permutation.
#pragma omp parallel num_threads(nt)
    {
        std::uint32_t* const local = m_local.data() + std::size_t(omp_get_thread_num()) * bucket_cells;
#pragma omp for schedule(dynamic, 1)
        for (std::ptrdiff_t k = 0; k < std::ptrdiff_t(nbuckets); ++k) {
            const std::uint32_t first = std::uint32_t(k) * std::uint32_t(bucket_cells);
            const std::uint32_t cells = std::uint32_t(std::min(bucket_cells, ncells - first));
            const std::uint32_t b = m_bucket_start[k], e = m_bucket_start[k + 1];
            std::fill_n(local, cells, 0u);
            for (std::uint32_t i = b; i < e; ++i) ++local[m_bucket_key[i] - first];
            std::uint32_t at = b;
            for (std::uint32_t c = 0; c < cells; ++c) {
                m_cell_start[first + c] = at;
                const std::uint32_t n = local[c];
                local[c] = at;
                at += n;
            }
            for (std::uint32_t i = b; i < e; ++i) {
                m_from_bucket[local[m_bucket_key[i] - first]++] = i;
            }
        }
    }
    m_cell_start[ncells] = std::uint32_t(count);

    // One tile per non-empty slab.
    m_tiles.clear();
    const std::size_t plane = kp.mult[D - 1];
    const int T = slab_thickness<D>();
    for (int s = 0; s * T < grid.n[D - 1]; ++s) {
        const std::size_t c0 = plane * std::size_t(s * T);
        const std::size_t c1 = plane * std::size_t(std::min(grid.n[D - 1], (s + 1) * T));
        const TileRange r{m_cell_start[c0], m_cell_start[c1], s};
        if (r.end > r.begin) m_tiles.push_back(r);
    }
}

template <int D>
std::span<const std::uint32_t> Binning<D>::permutation() {
    if (!m_perm_formed) {
        const std::ptrdiff_t n = std::ptrdiff_t(m_from_bucket.size());
        m_perm.resize(std::size_t(n));
#pragma omp parallel for schedule(static)
        for (std::ptrdiff_t k = 0; k < n; ++k) m_perm[k] = original_index(std::size_t(k));
        m_perm_formed = true;
    }
    return m_perm;
}

template <int D>
void Binning<D>::permute_column(const real* from, real* to, real* via, bool back) const {
    const std::ptrdiff_t n = std::ptrdiff_t(m_from_bucket.size()), nb = std::ptrdiff_t(m_bucket_start.size()) - 1;
    const std::uint32_t* const pos = m_bucket_pos.data();
    const std::uint32_t* const fb = m_from_bucket.data();
    const std::uint32_t* const start = m_bucket_start.data();
    // A bucket's range of `via` has left the caches since the whole column went through it: asked
    // for line by line in order, ahead of the reads or writes in random order inside it.
    const auto fetch = [&](std::ptrdiff_t k) {
        for (std::uint32_t j = start[k]; j < start[k + 1]; j += 64 / sizeof(real)) __builtin_prefetch(via + j);
    };
#pragma omp parallel
    {
        if (!back) {
#pragma omp for schedule(static)
            for (std::ptrdiff_t i = 0; i < n; ++i) via[pos[i]] = from[i];
#pragma omp for schedule(dynamic, 1)
            for (std::ptrdiff_t k = 0; k < nb; ++k) {
                fetch(k);
                for (std::uint32_t j = start[k]; j < start[k + 1]; ++j) to[j] = via[fb[j]];
            }
        } else {
#pragma omp for schedule(dynamic, 1)
            for (std::ptrdiff_t k = 0; k < nb; ++k) {
                fetch(k);
                for (std::uint32_t j = start[k]; j < start[k + 1]; ++j) via[fb[j]] = from[j];
            }
#pragma omp for schedule(static)
            for (std::ptrdiff_t i = 0; i < n; ++i) to[i] = via[pos[i]];
        }
    }
}

template class Binning<1>;
template class Binning<2>;
template class Binning<3>;
template std::size_t bin_keys<1>(const BinKeyParams<1>&, const std::array<const real*, 1>&, std::size_t, std::size_t,
                                 std::uint32_t*);
template std::size_t bin_keys<2>(const BinKeyParams<2>&, const std::array<const real*, 2>&, std::size_t, std::size_t,
                                 std::uint32_t*);
template std::size_t bin_keys<3>(const BinKeyParams<3>&, const std::array<const real*, 3>&, std::size_t, std::size_t,
                                 std::uint32_t*);

} // namespace pmf
