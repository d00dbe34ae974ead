// engine/fft RowTransform: DST-I and DCT-I of many rows by packed complex FFTs, against the
// definitions (FFTW's RODFT00 / REDFT00, summed directly), for odd and even row counts, in place
// and out of place, and their self-inverse scale.
#include "engine/error.hpp"
#include "engine/fft.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace {

using pmf::R2RKind;
using std::numbers::pi;

/// FFTW's definitions (fftw3 manual, "1d Real-odd DFTs (DSTs)" and "1d Real-even DFTs (DCTs)").
std::vector<double> direct(R2RKind kind, const std::vector<double>& x, int n, int rows) {
    std::vector<double> y(x.size());
    for (int r = 0; r < rows; ++r) {
        const double* a = x.data() + std::size_t(r) * n;
        for (int k = 0; k < n; ++k) {
            double s = 0;
            if (kind == R2RKind::dst1) {
                for (int j = 0; j < n; ++j) s += 2 * a[j] * std::sin(pi * (j + 1) * (k + 1) / (n + 1));
            } else {
                s = a[0] + ((k % 2) ? -1.0 : 1.0) * a[n - 1];
                for (int j = 1; j < n - 1; ++j) s += 2 * a[j] * std::cos(pi * j * k / (n - 1));
            }
            y[std::size_t(r) * n + k] = s;
        }
    }
    return y;
}

} // namespace

TEST(RowTransform, MatchesTheDefinitionsAndIsSelfInverse) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> U(-1, 1);
    for (R2RKind kind : {R2RKind::dst1, R2RKind::dct1})
        for (int n : {1, 2, 3, 8, 127})
            for (int rows : {1, 4, 7}) {
                if (kind == R2RKind::dct1 && n < 2) continue;
                SCOPED_TRACE(testing::Message() << (kind == R2RKind::dst1 ? "dst1" : "dct1") << " n " << n << " rows " << rows);
                std::vector<double> x(std::size_t(n) * rows), y(x.size());
                for (double& v : x) v = U(rng);
                const pmf::RowTransform t(kind, n, rows);
                t.execute(x.data(), y.data());
                const auto ref = direct(kind, x, n, rows);
                double scale = 0, err = 0;
                for (std::size_t i = 0; i < x.size(); ++i) scale = std::max(scale, std::abs(ref[i])), err = std::max(err, std::abs(y[i] - ref[i]));
                EXPECT_LE(err, 1e-13 * scale); // round-off of an FFT of length ≤ 256
                // in place, and back: T(T(x)) = c x
                std::vector<double> z = y;
                t.execute(z.data(), z.data());
                double back = 0;
                for (std::size_t i = 0; i < x.size(); ++i) back = std::max(back, std::abs(z[i] / t.self_inverse_scale() - x[i]));
                EXPECT_LE(back, 1e-14 * n);
            }
}

TEST(RowTransform, RejectsOtherKindsAndEmptyShapes) {
    EXPECT_THROW(pmf::RowTransform(R2RKind::r2hc, 8, 2), pmf::Error);
    EXPECT_THROW(pmf::RowTransform(R2RKind::dct1, 1, 2), pmf::Error);
    EXPECT_THROW(pmf::RowTransform(R2RKind::dst1, 8, 0), pmf::Error);
}

TEST(RowTransform2D, MatchesFftwsTwoDimensionalPlanForEveryPairOfKinds) {
    // forward: the spectrum y fastest, equal to FFTW's 2D r2r plan of the same kinds (x fastest)
    // up to the transpose; backward(forward(x)) = c_x c_y x.
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> U(-1, 1);
    for (R2RKind kx : {R2RKind::dst1, R2RKind::dct1})
        for (R2RKind ky : {R2RKind::dst1, R2RKind::dct1})
            for (auto [nx, ny] : {std::pair{2, 3}, std::pair{7, 4}, std::pair{15, 31}}) {
                SCOPED_TRACE(testing::Message() << int(kx) << " " << int(ky) << " " << nx << "x" << ny);
                const std::array<int, 2> n = {nx, ny};
                const std::array<R2RKind, 2> k = {kx, ky};
                pmf::AlignedBuffer<double> x(std::size_t(nx) * ny), ref(x.size()), spec(x.size()), back(x.size());
                for (std::size_t i = 0; i < x.size(); ++i) x[i] = U(rng);
                pmf::AlignedBuffer<double> in = x; // FFTW may not keep its input
                pmf::FftPlan::r2r(n, k).execute_r2r(in.data(), ref.data());
                const pmf::RowTransform2D t(k, n);
                t.forward(x.data(), spec.data());
                double scale = 0, err = 0;
                for (int j = 0; j < ny; ++j)
                    for (int i = 0; i < nx; ++i) {
                        const double r = ref[std::size_t(j) * nx + i];
                        scale = std::max(scale, std::abs(r));
                        err = std::max(err, std::abs(spec[std::size_t(i) * ny + j] - r));
                    }
                EXPECT_LE(err, 1e-13 * scale);
                t.backward(spec.data(), back.data());
                const double c = (kx == R2RKind::dst1 ? 2.0 * (nx + 1) : 2.0 * (nx - 1)) *
                                 (ky == R2RKind::dst1 ? 2.0 * (ny + 1) : 2.0 * (ny - 1));
                double b = 0;
                for (std::size_t i = 0; i < x.size(); ++i) b = std::max(b, std::abs(back[i] / c - x[i]));
                EXPECT_LE(b, 1e-14 * (nx + ny));
            }
}
