#include "engine/fft.hpp"

#include "engine/error.hpp"

#include <fftw3.h>

#include <algorithm>
#include <omp.h>

#include <mutex>

namespace pmf {

namespace {
std::mutex g_planner;
bool g_initialised = false;

unsigned flags_of(FftRigour r) {
    switch (r) {
    case FftRigour::estimate: return FFTW_ESTIMATE;
    case FftRigour::measure: return FFTW_MEASURE;
    case FftRigour::patient: return FFTW_PATIENT;
    }
    return FFTW_ESTIMATE;
}

fftw_r2r_kind kind_of(R2RKind k) {
    switch (k) {
    case R2RKind::r2hc: return FFTW_R2HC;
    case R2RKind::hc2r: return FFTW_HC2R;
    case R2RKind::dst1: return FFTW_RODFT00;
    case R2RKind::dct1: return FFTW_REDFT00;
    }
    return FFTW_R2HC;
}

/// FFTW dims: slowest first.
std::vector<int> reversed(std::span<const int> n) { return {n.rbegin(), n.rend()}; }

std::size_t product(std::span<const int> n) {
    std::size_t s = 1;
    for (int v : n) s *= std::size_t(v);
    return s;
}

void check_shape(std::span<const int> n, const char* where) {
    require(!n.empty() && n.size() <= 3, where, "1 to 3 dimensions, got ", n.size());
    for (int v : n) require(v >= 1, where, "every extent must be >= 1, got ", v);
}
} // namespace

FftRigour parse_fft_rigour(std::string_view s) {
    for (FftRigour r : {FftRigour::estimate, FftRigour::measure, FftRigour::patient})
        if (s == to_string(r)) return r;
    fail("parse_fft_rigour", "unknown FFT plan rigour '", s, "'; allowed: estimate, measure, patient");
}

std::string_view to_string(FftRigour r) {
    switch (r) {
    case FftRigour::estimate: return "estimate";
    case FftRigour::measure: return "measure";
    case FftRigour::patient: return "patient";
    }
    return "?";
}

void fft_initialise() {
    std::lock_guard lock(g_planner);
    if (g_initialised) return;
    require(fftw_init_threads() != 0, "fft_initialise", "fftw_init_threads failed");
    g_initialised = true;
}

FftPlan::~FftPlan() {
    if (!m_plan) return;
    std::lock_guard lock(g_planner);
    fftw_destroy_plan(static_cast<fftw_plan>(m_plan));
}
FftPlan::FftPlan(FftPlan&& o) noexcept : m_plan(o.m_plan), m_real(o.m_real), m_complex(o.m_complex), m_kind(o.m_kind) {
    o.m_plan = nullptr;
}
FftPlan& FftPlan::operator=(FftPlan&& o) noexcept {
    if (this != &o) {
        FftPlan tmp(std::move(*this));
        m_plan = o.m_plan;
        m_real = o.m_real;
        m_complex = o.m_complex;
        m_kind = o.m_kind;
        o.m_plan = nullptr;
    }
    return *this;
}

FftPlan FftPlan::r2c(std::span<const int> n, FftRigour rigour) {
    check_shape(n, "FftPlan::r2c");
    fft_initialise();
    FftPlan p;
    p.m_kind = 0;
    p.m_real = product(n);
    p.m_complex = p.m_real / n[0] * (n[0] / 2 + 1);
    AlignedBuffer<double> in(p.m_real);
    AlignedBuffer<Complex> out(p.m_complex);
    const auto dims = reversed(n);
    std::lock_guard lock(g_planner);
    fftw_plan_with_nthreads(omp_get_max_threads());
    p.m_plan = fftw_plan_dft_r2c(int(dims.size()), dims.data(), in.data(),
                                 reinterpret_cast<fftw_complex*>(out.data()), flags_of(rigour));
    require(p.m_plan != nullptr, "FftPlan::r2c", "FFTW could not plan the transform");
    return p;
}

FftPlan FftPlan::c2r(std::span<const int> n, FftRigour rigour) {
    check_shape(n, "FftPlan::c2r");
    fft_initialise();
    FftPlan p;
    p.m_kind = 1;
    p.m_real = product(n);
    p.m_complex = p.m_real / n[0] * (n[0] / 2 + 1);
    AlignedBuffer<double> out(p.m_real);
    AlignedBuffer<Complex> in(p.m_complex);
    const auto dims = reversed(n);
    std::lock_guard lock(g_planner);
    fftw_plan_with_nthreads(omp_get_max_threads());
    p.m_plan = fftw_plan_dft_c2r(int(dims.size()), dims.data(), reinterpret_cast<fftw_complex*>(in.data()),
                                 out.data(), flags_of(rigour) | FFTW_DESTROY_INPUT);
    require(p.m_plan != nullptr, "FftPlan::c2r", "FFTW could not plan the transform");
    return p;
}

FftPlan FftPlan::r2r(std::span<const int> n, std::span<const R2RKind> kinds, FftRigour rigour) {
    check_shape(n, "FftPlan::r2r");
    require(kinds.size() == n.size(), "FftPlan::r2r", kinds.size(), " kinds for ", n.size(), " axes");
    fft_initialise();
    FftPlan p;
    p.m_kind = 2;
    p.m_real = product(n);
    AlignedBuffer<double> in(p.m_real), out(p.m_real);
    const auto dims = reversed(n);
    std::vector<fftw_r2r_kind> k;
    for (auto it = kinds.rbegin(); it != kinds.rend(); ++it) k.push_back(kind_of(*it));
    std::lock_guard lock(g_planner);
    fftw_plan_with_nthreads(omp_get_max_threads());
    p.m_plan = fftw_plan_r2r(int(dims.size()), dims.data(), in.data(), out.data(), k.data(), flags_of(rigour));
    require(p.m_plan != nullptr, "FftPlan::r2r", "FFTW could not plan the transform");
    return p;
}

FftPlan FftPlan::dft_rows(int n, int howmany, FftRigour rigour) {
    require(n >= 1 && howmany >= 1, "FftPlan::dft_rows", "length ", n, " and count ", howmany, " must be >= 1");
    fft_initialise();
    FftPlan p;
    p.m_kind = 3;
    p.m_complex = std::size_t(n) * std::size_t(howmany);
    AlignedBuffer<Complex> in(p.m_complex), out(p.m_complex);
    auto* i = reinterpret_cast<fftw_complex*>(in.data());
    auto* o = reinterpret_cast<fftw_complex*>(out.data());
    std::lock_guard lock(g_planner);
    fftw_plan_with_nthreads(omp_get_max_threads());
    p.m_plan = fftw_plan_many_dft(1, &n, howmany, i, nullptr, 1, n, o, nullptr, 1, n, FFTW_FORWARD, flags_of(rigour));
    require(p.m_plan != nullptr, "FftPlan::dft_rows", "FFTW could not plan the transform");
    return p;
}

void FftPlan::execute_dft(Complex* in, Complex* out) const {
    require(m_plan && m_kind == 3, "FftPlan::execute_dft", "not a complex DFT plan");
    require(in != out, "FftPlan::execute_dft", "planned out of place: in and out must differ");
    fftw_execute_dft(static_cast<fftw_plan>(m_plan), reinterpret_cast<fftw_complex*>(in), reinterpret_cast<fftw_complex*>(out));
}

RowTransform::RowTransform(R2RKind kind, int n, int rows, FftRigour rigour) : m_kind(kind), m_n(n), m_rows(rows) {
    require(kind == R2RKind::dst1 || kind == R2RKind::dct1, "RowTransform", "kind must be dst1 or dct1");
    require(rows >= 1 && n >= (kind == R2RKind::dct1 ? 2 : 1), "RowTransform", "length ", n, " (dct1: >= 2, dst1: >= 1) and ",
            rows, " rows (>= 1)");
    m_len = kind == R2RKind::dst1 ? 2 * (n + 1) : 2 * (n - 1);
    m_pairs = (rows + 1) / 2;
    m_plan = FftPlan::dft_rows(m_len, m_pairs, rigour);
    m_z.reset(m_plan.complex_size());
    m_Z.reset(m_plan.complex_size());
}

void RowTransform::execute(const double* in, double* out) const {
    const int n = m_n, L = m_len, rows = m_rows;
    const bool odd = m_kind == R2RKind::dst1;
    Complex* z = m_z.data();
#pragma omp parallel for schedule(static)
    for (int p = 0; p < m_pairs; ++p) {
        const double* a = in + std::ptrdiff_t(2 * p) * n;
        const double* b = 2 * p + 1 < rows ? a + n : nullptr;
        Complex* e = z + std::ptrdiff_t(p) * L;
        auto x = [&](int j) { return Complex(a[j], b ? b[j] : 0.0); };
        if (odd) {
            e[0] = e[n + 1] = 0;
            for (int j = 0; j < n; ++j) e[j + 1] = x(j), e[L - 1 - j] = -x(j);
        } else {
            for (int j = 0; j < n; ++j) e[j] = x(j);
            for (int j = 1; j < n - 1; ++j) e[L - j] = x(j);
        }
    }
    m_plan.execute_dft(z, m_Z.data());
    const Complex* Z = m_Z.data();
#pragma omp parallel for schedule(static)
    for (int p = 0; p < m_pairs; ++p) {
        double* a = out + std::ptrdiff_t(2 * p) * n;
        double* b = 2 * p + 1 < rows ? a + n : nullptr;
        const Complex* s = Z + std::ptrdiff_t(p) * L;
        if (odd) { // Z_{k+1} = −i Y^a_k + Y^b_k
            for (int k = 0; k < n; ++k) a[k] = -s[k + 1].imag();
            if (b)
                for (int k = 0; k < n; ++k) b[k] = s[k + 1].real();
        } else { // Z_k = Y^a_k + i Y^b_k
            for (int k = 0; k < n; ++k) a[k] = s[k].real();
            if (b)
                for (int k = 0; k < n; ++k) b[k] = s[k].imag();
        }
    }
}

void transpose(const double* a, double* b, int nx, int ny) {
    constexpr int B = 32;
    const int bx = (nx + B - 1) / B, by = (ny + B - 1) / B;
#pragma omp parallel for schedule(static)
    for (int t = 0; t < bx * by; ++t) {
        const int i0 = (t % bx) * B, j0 = (t / bx) * B;
        const int i1 = std::min(nx, i0 + B), j1 = std::min(ny, j0 + B);
        for (int i = i0; i < i1; ++i)
            for (int j = j0; j < j1; ++j) b[std::size_t(i) * std::size_t(ny) + std::size_t(j)] = a[std::size_t(j) * std::size_t(nx) + std::size_t(i)];
    }
}

RowTransform2D::RowTransform2D(std::array<R2RKind, 2> kinds, std::array<int, 2> n, FftRigour rigour)
    : m_n(n), m_x(kinds[0], n[0], n[1], rigour), m_y(kinds[1], n[1], n[0], rigour), m_work(size()) {}

void RowTransform2D::forward(const double* in, double* out) const {
    m_x.execute(in, m_work.data());
    transpose(m_work.data(), out, m_n[0], m_n[1]);
    m_y.execute(out, out);
}

void RowTransform2D::backward(double* in, double* out) const {
    require(in != out, "RowTransform2D::backward", "in and out must differ");
    m_y.execute(in, in);
    transpose(in, out, m_n[1], m_n[0]);
    m_x.execute(out, out);
}

void FftPlan::execute_r2c(double* in, Complex* out) const {
    require(m_plan && m_kind == 0, "FftPlan::execute_r2c", "not an r2c plan");
    fftw_execute_dft_r2c(static_cast<fftw_plan>(m_plan), in, reinterpret_cast<fftw_complex*>(out));
}
void FftPlan::execute_c2r(Complex* in, double* out) const {
    require(m_plan && m_kind == 1, "FftPlan::execute_c2r", "not a c2r plan");
    fftw_execute_dft_c2r(static_cast<fftw_plan>(m_plan), reinterpret_cast<fftw_complex*>(in), out);
}
void FftPlan::execute_r2r(double* in, double* out) const {
    require(m_plan && m_kind == 2, "FftPlan::execute_r2r", "not an r2r plan");
    fftw_execute_r2r(static_cast<fftw_plan>(m_plan), in, out);
}

} // namespace pmf
