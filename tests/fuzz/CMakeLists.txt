# libFuzzer targets of the readers (HAIR_BUILD_FUZZ, clang): fuzz_<reader> for each reader, and
# fuzz_seeds, which writes their seed inputs. scripts/fuzz.sh builds and runs them.
set(hair_fuzz_readers geo bgeo bgeo_sc usda obj tfx tfxmesh hair pc2 params)
foreach(reader IN LISTS hair_fuzz_readers)
  add_executable(fuzz_${reader} fuzz_reader.cc)
  target_compile_definitions(fuzz_${reader} PRIVATE HAIR_FUZZ_READER="${reader}")
  target_link_libraries(fuzz_${reader} PRIVATE hair::io hair::core)
  target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
endforeach()
add_executable(fuzz_seeds fuzz_seeds.cc)
target_link_libraries(fuzz_seeds PRIVATE hair::io hair::core)
