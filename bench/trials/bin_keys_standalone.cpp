// Trial, not part of the build: the binning's key pass alone on 128³ shuffled 3D particles, the
// engine's scalar form (scalar) against AVX-512 (vec: the keys, then the bucket counts), medians
// of 7, ns a particle. The README's 4.84 against 1.25 ns came from:
//   g++ -O2 -march=native bench/trials/bin_keys_standalone.cpp -o /tmp/bin_keys && /tmp/bin_keys
#include <chrono>
#include <cstdio>
#include <cstdint>
#include <vector>
#include <random>
#include <algorithm>
#include <functional>
#include <immintrin.h>
using clk = std::chrono::steady_clock;
inline int axis_cell(double s, int n, int past_end) { return s >= 0 ? (s < n ? int(s) : past_end) : 0; }
int main() {
    const int n = 128; const size_t N = size_t(n) * n * n;
    std::vector<double> px(N), py(N), pz(N);
    std::mt19937_64 rng(1); std::uniform_real_distribution<double> U(0, 1);
    for (size_t i = 0; i < N; ++i) px[i] = U(rng), py[i] = U(rng), pz[i] = U(rng);
    const double* pos[3] = {px.data(), py.data(), pz.data()};
    std::vector<uint32_t> key(N), cnt(1024);
    double lo[3] = {0, 0, 0}, inv_h[3] = {128, 128, 128}, hi_ok[3] = {1, 1, 1};
    uint32_t mult[3] = {1, 128, 128 * 128}; int past_end[3] = {127, 127, 127};
    auto scalar = [&] {
        size_t bad = ~size_t(0);
        for (size_t i = 0; i < N; ++i) {
            uint32_t k = 0; bool ok = true;
            for (int d = 0; d < 3; ++d) {
                const double x = pos[d][i];
                ok = ok && x >= lo[d] && x <= hi_ok[d];
                const int c = axis_cell((x - lo[d]) * inv_h[d], n, past_end[d]);
                k += uint32_t(c) * mult[d];
            }
            if (!ok) { if (bad == ~size_t(0)) bad = i; k = 0; }
            key[i] = k; ++cnt[k >> 14];
        }
        return bad;
    };
    auto vec = [&] {
        size_t bad = ~size_t(0);
        __m512d vlo[3], vih[3], vhi[3], vn[3], vpe[3];
        for (int d = 0; d < 3; ++d) vlo[d] = _mm512_set1_pd(lo[d]), vih[d] = _mm512_set1_pd(inv_h[d]), vhi[d] = _mm512_set1_pd(hi_ok[d]), vn[d] = _mm512_set1_pd(n), vpe[d] = _mm512_set1_pd(past_end[d]);
        size_t i = 0;
        for (; i + 8 <= N; i += 8) {
            __m256i k = _mm256_setzero_si256(); __mmask8 ok = 0xff;
            for (int d = 0; d < 3; ++d) {
                __m512d x = _mm512_loadu_pd(pos[d] + i);
                ok &= _mm512_cmp_pd_mask(x, vlo[d], _CMP_GE_OQ) & _mm512_cmp_pd_mask(x, vhi[d], _CMP_LE_OQ);
                __m512d s = _mm512_mul_pd(_mm512_sub_pd(x, vlo[d]), vih[d]);
                s = _mm512_max_pd(s, _mm512_setzero_pd());
                s = _mm512_mask_mov_pd(s, _mm512_cmp_pd_mask(s, vn[d], _CMP_GE_OQ), vpe[d]);
                __m256i c = _mm512_cvttpd_epi32(s);
                k = _mm256_add_epi32(k, _mm256_mullo_epi32(c, _mm256_set1_epi32(mult[d])));
            }
            if (ok != 0xff) { if (bad == ~size_t(0)) bad = i + __builtin_ctz(~ok & 0xff); k = _mm256_maskz_mov_epi32(ok, k); }
            _mm256_storeu_si256((__m256i*)(key.data() + i), k);
        }
        for (size_t j = 0; j < N; ++j) ++cnt[key[j] >> 14];
        return bad;
    };
    for (int rep = 0; rep < 3; ++rep) {
        for (auto [name, f] : {std::pair<const char*, std::function<size_t()>>{"scalar", scalar}, {"vec", vec}}) {
            std::vector<double> t;
            for (int r = 0; r < 7; ++r) { auto t0 = clk::now(); volatile size_t b = f(); (void)b; t.push_back(std::chrono::duration<double>(clk::now() - t0).count()); }
            std::sort(t.begin(), t.end());
            printf("%-8s %.3f ns/particle\n", name, t[3] / N * 1e9);
        }
    }
}
