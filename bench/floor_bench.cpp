// floor/3d/mp4/<variant>: bench/floor_kernels.hpp on a 128³ lattice (smoke: 16³), 1 thread, the
// AVX-512 build only. Run them beside the engine's kernels in one run:
//   ./pmflow bench --filter '^(floor/|p2m/3d/mp4/simd/lattice|m2p3/3d/mp4/simd/lattice)'
#include "bench_support.hpp"
#include "engine/aligned_buffer.hpp"
#include "engine/isa.hpp"
#include "engine/mesh.hpp"
#include "floor_kernels.hpp"

#include <cmath>
#include <functional>
#include <memory>

namespace pmf::bench {

namespace {

struct FloorSet {
    int n = 0;
    std::size_t count = 0;
    AlignedBuffer<real> pos[3], q, out[3];
    MeshField<3> mesh;
    real sink = 0;

    FloorSet() {
        n = smoke() ? 16 : 128;
        count = std::size_t(n) * n * n;
        for (auto& b : pos) b.reset(count);
        for (auto& b : out) b.reset(count);
        q.reset(count);
        std::size_t p = 0;
        for (int k = 0; k < n; ++k)
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i, ++p) {
                    const int c[3] = {i, j, k};
                    // Displacements in [0.05, 0.35] cells, smooth and different for every
                    // particle: every batch of 8 stays a lattice as located.
                    for (int d = 0; d < 3; ++d)
                        pos[d].data()[p] = real(c[d] + 0.2 + 0.15 * std::sin(6.283185307179586 * (i + 2 * j + 3 * k) / n + d));
                    q.data()[p] = real(1 + 0.5 * std::sin(0.001 * double(p)));
                }
        mesh.reset(Grid<3>::periodic_box(n, 0.0, double(n)), 3, 6);
        for (int c = 0; c < 3; ++c)
            for (std::size_t k = 0; k < mesh.storage_size(); ++k) mesh.storage(c)[k] = real(std::sin(0.001 * double(k) + c));
    }
    floor::Args args() {
        floor::Args a{};
        for (int d = 0; d < 3; ++d) a.pos[d] = pos[d].data();
        a.q = q.data();
        a.count = count;
        const auto v = mesh.view();
        for (int c = 0; c < 3; ++c) a.mesh[c] = v.comp(c), a.out[c] = out[c].data();
        a.sy = v.stride[1];
        a.sz = v.stride[2];
        a.sink = &sink;
        return a;
    }
};

FloorSet& floor_set() {
    static std::unique_ptr<FloorSet> s;
    if (!s) s = std::make_unique<FloorSet>();
    return *s;
}

void bm_floor(benchmark::State& st, const std::function<void(const floor::Args&)>& f) {
    auto& S = floor_set();
    const auto a = S.args();
    ItemTimer t;
    for (auto _ : st) {
        t.start();
        f(a);
        benchmark::ClobberMemory();
        t.stop();
    }
    st.counters["ns_per_particle"] = t.ns_per(double(S.count), st);
}

} // namespace

void register_floor() {
    if (!cpu_supports(Isa::avx512)) return; // floor_kernels.cpp is AVX-512 code
    using F = std::function<void(const floor::Args&)>;
    const std::pair<const char*, F> variants[] = {
        {"locate", [](const floor::Args& a) { floor::locate(a); }},
        {"p2m_rows", [](const floor::Args& a) { floor::p2m_rows(a, true); }},
        {"p2m_rows_l1", [](const floor::Args& a) { floor::p2m_rows(a, false); }},
        {"m2p3_rows", [](const floor::Args& a) { floor::m2p3_rows(a, true, true); }},
        {"m2p3_rows_l1", [](const floor::Args& a) { floor::m2p3_rows(a, false, true); }},
        {"m2p3_loads", [](const floor::Args& a) { floor::m2p3_rows(a, true, false); }},
    };
    for (const auto& [name, f] : variants)
        add(std::string("floor/3d/mp4/") + name, [f = f](benchmark::State& st) { bm_floor(st, f); });
}

} // namespace pmf::bench
