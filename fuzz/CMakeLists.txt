# libFuzzer targets on both scenario readers (the sanitize preset: Debian's clang, with AddressSanitizer and
# UndefinedBehaviorSanitizer on the whole library). scripts/fuzz runs each for a bounded time from scenarios/.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "EMFF_BUILD_FUZZERS needs clang (libFuzzer); use the sanitize preset")
endif()
foreach(reader IN ITEMS scenario formation_scenario)
  add_executable(emff_${reader}_fuzzer ${reader}_fuzzer.cpp)
  target_link_libraries(emff_${reader}_fuzzer PRIVATE emff::emff)
  target_link_options(emff_${reader}_fuzzer PRIVATE -fsanitize=fuzzer)
  target_compile_options(emff_${reader}_fuzzer PRIVATE ${EMFF_FRONTEND_COMPILE_OPTIONS})
endforeach()
