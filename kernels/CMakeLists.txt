# pmf::kernels — stencils, P2M/M2P, remeshing, mesh operators, Poisson solvers, integrators.
# Tuned kernels live in <kernel>_impl.hpp as templates on the xsimd architecture, in structs
# <Struct><Isa I, int D>. Each (struct, D, ISA of PMF_ISA_LIST) is compiled as its own translation
# unit with that ISA's flags only, so that the build compiles them side by side (one unit holding
# every dimension of P2M and M2P took 796 s of CPU under the sanitizers, 2026-12-20, and was most of
# CI's critical path); <kernel>.cpp dispatches at run time.
set(PMF_TUNED_KERNELS
  "particle_mesh:P2MKernel"
  "particle_mesh:M2PKernel"
  "remesh_split:SplitRemeshKernel"
  "binning_keys:BinKeysKernel"
)

add_library(pmf_kernels
  binning_keys.cpp
  operators.cpp
  particle_mesh.cpp
  poisson.cpp
  remesh.cpp
  remesh_split.cpp
  reference/particle_mesh.cpp
  reference/remesh_split.cpp
)
add_library(pmf::kernels ALIAS pmf_kernels)
# Kernels contributed alongside a driver (plain C++, no per-ISA code): built when present.
foreach(extra levelset variable_poisson)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${extra}.cpp)
    target_sources(pmf_kernels PRIVATE ${extra}.cpp)
  endif()
endforeach()
target_link_libraries(pmf_kernels PUBLIC pmf::engine)

foreach(entry IN LISTS PMF_TUNED_KERNELS)
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 KERNEL)
  list(GET parts 1 STRUCT)
  foreach(isa IN LISTS PMF_ISA_LIST)
    foreach(DIM 1 2 3)
      set(ISA ${isa})
      set(src ${CMAKE_CURRENT_BINARY_DIR}/arch/${STRUCT}_${DIM}d_${isa}.cpp)
      configure_file(arch/instantiate.cpp.in ${src} @ONLY)
      target_sources(pmf_kernels PRIVATE ${src})
      set_source_files_properties(${src} PROPERTIES COMPILE_OPTIONS "${PMF_FLAGS_${isa}}")
    endforeach()
  endforeach()
endforeach()
foreach(isa IN LISTS PMF_ISA_LIST)
  string(TOUPPER ${isa} ISA)
  target_compile_definitions(pmf_kernels PRIVATE PMF_ISA_${ISA})
endforeach()
