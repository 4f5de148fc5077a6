set(HAIR_CORE_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/attributes.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/capture.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/deform.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/deform_scalar.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/guides.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/kernel/copy_avx2.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/kernel/copy_avx512.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/kernel/copy_generic.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/kernel/dispatch.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/large_pages.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/spatial_index.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/velocity.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/check.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/curves.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/mesh.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/node.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/params.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/reference/deform_reference.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/skin.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/text.cc
  CACHE INTERNAL "hair::core sources (also compiled into the sanitizer test build)")
add_library(hair_core ${HAIR_CORE_SOURCES})
add_library(hair::core ALIAS hair_core)
set_target_properties(hair_core PROPERTIES EXPORT_NAME core)
target_include_directories(hair_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(hair_core PUBLIC Eigen3::Eigen
                      PRIVATE $<BUILD_INTERFACE:hair_warnings> TBB::tbb nanoflann::nanoflann)

# The SIMD kernel is compiled three times (kernel/copy_*.cc): for any CPU and, on x86-64, for
# AVX2 and for AVX-512, picked at run time. All give the same bits (results must not depend on
# the machine): contraction is off in each, so the only fused multiply-adds are the kernel's
# own, rounded once in every copy (the AVX2 copy needs FMA3). A function, because source
# properties are per directory and the sanitizer build compiles these files again in tests/.
function(hair_kernel_source_flags)
  set(core ${PROJECT_SOURCE_DIR}/core/src)
  set_source_files_properties(${core}/kernel/copy_generic.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
    set_source_files_properties(${core}/kernel/copy_avx2.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-mavx2;-mfma")
    # (GCC 12 warns inside its own avx512fintrin.h on _mm512_undefined_ps, GCC bug 105593.)
    set_source_files_properties(${core}/kernel/copy_avx512.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-mavx512f;-mfma;-Wno-maybe-uninitialized")
  endif()
endfunction()
hair_kernel_source_flags()
