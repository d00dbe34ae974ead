// The one run-time → compile-time dispatch helper for stencils (DESIGN.md §2.8):
//   dispatch_stencil("mp4", [&]<class S>() { run<S>(args); });
#pragma once
#include "engine/error.hpp"
#include "kernels/stencil.hpp"

#include <array>
#include <string>
#include <string_view>

namespace pmf::kernels {

template <class... S>
struct StencilList {};

using AllStencils = StencilList<Cic, M3, Lambda2, MPrime4, Lambda42, Lambda64, Lambda84>;

inline constexpr std::array<std::string_view, 7> stencil_names = {"cic",     "m3",       "lambda2", "mp4",
                                                                  "lambda42", "lambda64", "lambda84"};

inline std::string stencil_name_list() {
    std::string s;
    for (auto n : stencil_names) s += (s.empty() ? "" : ", ") + std::string(n);
    return s;
}

template <class F, class... S>
decltype(auto) dispatch_stencil_in(StencilList<S...>, std::string_view name, F&& f, std::string_view where) {
    using R = decltype(f.template operator()<Cic>());
    if constexpr (std::is_void_v<R>) {
        bool done = ((name == S::name ? (f.template operator()<S>(), true) : false) || ...);
        if (!done) fail(where, "unknown stencil '", name, "'; allowed: ", stencil_name_list());
    } else {
        R result{};
        bool done = ((name == S::name ? (result = f.template operator()<S>(), true) : false) || ...);
        if (!done) fail(where, "unknown stencil '", name, "'; allowed: ", stencil_name_list());
        return result;
    }
}

/// Index of a stencil name in stencil_names; throws pmf::Error listing the allowed names.
inline int stencil_id(std::string_view name, std::string_view where = "stencil_id") {
    for (int i = 0; i < int(stencil_names.size()); ++i)
        if (stencil_names[i] == name) return i;
    fail(where, "unknown stencil '", name, "'; allowed: ", stencil_name_list());
}

/// f.template operator()<S>() for the stencil of index id (no error path: for per-ISA code, whose
/// callers validated the name with stencil_id()).
template <class F, class... S>
void dispatch_stencil_id_in(StencilList<S...>, int id, F&& f) {
    int i = 0;
    (void)((i++ == id ? (f.template operator()<S>(), true) : false) || ...);
}
template <class F>
void dispatch_stencil_id(int id, F&& f) {
    dispatch_stencil_id_in(AllStencils{}, id, std::forward<F>(f));
}

template <class F>
decltype(auto) dispatch_stencil(std::string_view name, F&& f, std::string_view where = "dispatch_stencil") {
    return dispatch_stencil_in(AllStencils{}, name, std::forward<F>(f), where);
}

} // namespace pmf::kernels
