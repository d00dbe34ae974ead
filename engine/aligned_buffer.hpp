// Owning, 64-byte aligned, zero-initialised storage for trivially copyable values.
#pragma once
#include "engine/config.hpp"
#include "engine/error.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <type_traits>
#include <utility>

#if __has_include(<sys/mman.h>)
#include <sys/mman.h>
#endif

namespace pmf {

template <class T>
class AlignedBuffer {
    static_assert(std::is_trivially_copyable_v<T>);
    struct Free {
        void operator()(T* p) const noexcept { std::free(p); }
    };

  public:
    AlignedBuffer() = default;
    explicit AlignedBuffer(std::size_t n) { reset(n); }
    AlignedBuffer(const AlignedBuffer& o) : AlignedBuffer(o.m_size) {
        if (m_size) std::memcpy(m_data.get(), o.m_data.get(), m_size * sizeof(T));
    }
    AlignedBuffer& operator=(const AlignedBuffer& o) {
        if (this == &o) return *this;
        if (m_size == o.m_size) { // reuse the storage: no allocation, no page faults
            if (m_size) std::memcpy(m_data.get(), o.m_data.get(), m_size * sizeof(T));
            return *this;
        }
        AlignedBuffer tmp(o);
        swap(tmp);
        return *this;
    }
    AlignedBuffer(AlignedBuffer&&) noexcept = default;
    AlignedBuffer& operator=(AlignedBuffer&&) noexcept = default;

    /// Discards the contents and makes n zeroed elements.
    void reset(std::size_t n) {
        m_data.reset();
        m_size = 0;
        if (n == 0) return;
        // Large buffers (particle fields, meshes) on transparent huge pages where the kernel
        // offers them on request (THP "madvise", Debian's default): a 128³ M2P streams ~10 arrays
        // of 16 MiB (same-run minima: m2p3/3d/cic 6.2–6.4 → 5.5–5.8 ns; M'4 within the noise).
        const bool huge = n * sizeof(T) >= huge_threshold;
        const std::size_t align = huge ? huge_page : alignment;
        const std::size_t bytes = (n * sizeof(T) + align - 1) / align * align;
        void* p = std::aligned_alloc(align, bytes);
        if (!p) fail("AlignedBuffer::reset", "out of memory allocating ", bytes, " bytes");
#ifdef MADV_HUGEPAGE
        if (huge) madvise(p, bytes, MADV_HUGEPAGE); // advice only: 4 KiB pages if refused
#endif
        std::memset(p, 0, bytes);
        m_data.reset(static_cast<T*>(p));
        m_size = n;
    }
    void swap(AlignedBuffer& o) noexcept {
        std::swap(m_data, o.m_data);
        std::swap(m_size, o.m_size);
    }
    /// Zeroes the buffer; above 1 MiB in 256 KiB chunks over the OpenMP threads (a mesh field of
    /// 128³ nodes × 3 components took 6.5 ms of one thread, a tenth of a serial P2M of it).
    void fill_zero() noexcept {
        constexpr std::size_t chunk = (std::size_t(1) << 18) / sizeof(T);
        const std::ptrdiff_t chunks = std::ptrdiff_t((m_size + chunk - 1) / chunk);
        T* const d = m_data.get();
#pragma omp parallel for schedule(static) if (chunks > 4)
        for (std::ptrdiff_t k = 0; k < chunks; ++k) {
            const std::size_t b = std::size_t(k) * chunk, e = std::min(m_size, b + chunk);
            std::memset(d + b, 0, (e - b) * sizeof(T));
        }
    }

    T* data() noexcept { return m_data.get(); }
    const T* data() const noexcept { return m_data.get(); }
    std::size_t size() const noexcept { return m_size; }
    T& operator[](std::size_t i) noexcept { return m_data.get()[i]; }
    const T& operator[](std::size_t i) const noexcept { return m_data.get()[i]; }

  private:
    static constexpr std::size_t huge_page = std::size_t(2) << 20, huge_threshold = std::size_t(4) << 20;
    std::unique_ptr<T, Free> m_data;
    std::size_t m_size = 0;
};

} // namespace pmf
