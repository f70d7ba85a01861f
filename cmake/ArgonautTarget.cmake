# argonaut_module(<name> [HEADER_ONLY] SOURCES ...): one library target per module, as STYLE.md
# shows: argonaut_<name> with alias argonaut::<name>, C++20, include/ as the public include dir,
# the project's warnings, and installation into the argonautTargets export set.
function(argonaut_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
      -Wno-sign-conversion -Wnon-virtual-dtor
      # GCC 12 reports false -Wrestrict positives inside std::string at -O3 (GCC bug 105329).
      $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict> -Wold-style-cast -Wcast-align -Wnull-dereference
      $<$<BOOL:${ARGONAUT_WERROR}>:-Werror>)
  endif()
  if(ARGONAUT_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
      -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

function(argonaut_module name)
  cmake_parse_arguments(ARG "HEADER_ONLY" "" "SOURCES" ${ARGN})
  set(target argonaut_${name})
  if(ARG_HEADER_ONLY)
    add_library(${target} INTERFACE)
    target_compile_features(${target} INTERFACE cxx_std_20)
    target_include_directories(${target} INTERFACE
      $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
  else()
    add_library(${target} ${ARG_SOURCES})
    target_compile_features(${target} PUBLIC cxx_std_20)
    set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON
      EXPORT_NAME ${name})
    target_include_directories(${target} PUBLIC
      $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
    argonaut_warnings(${target})
  endif()
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  add_library(argonaut::${name} ALIAS ${target})
  install(TARGETS ${target} EXPORT argonautTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/include)
    install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  endif()
endfunction()
