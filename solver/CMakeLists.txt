# rowflow_solver: mesh, flow, contact, hull, body, model and io in one static
# library. Every *_test.cc beside the code is one ctest executable.
set(ROWFLOW_SOLVER_DIRS mesh linalg flow contact hull body model io)

set(sources)
set(tests)
foreach(dir ${ROWFLOW_SOLVER_DIRS})
  file(GLOB dir_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cc)
  foreach(src ${dir_sources})
    if(src MATCHES "_test\\.cc$")
      list(APPEND tests ${src})
    else()
      list(APPEND sources ${src})
    endif()
  endforeach()
endforeach()

add_library(rowflow_solver STATIC ${sources})
target_include_directories(rowflow_solver PUBLIC ${PROJECT_SOURCE_DIR} ${GMSH_INCLUDE_DIR})
target_link_libraries(rowflow_solver PUBLIC Eigen3::Eigen fmt::fmt
  nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus ${GMSH_LIBRARY}
  PRIVATE PkgConfig::XXHASH)

foreach(test_src ${tests})
  get_filename_component(name ${test_src} NAME_WE)
  rowflow_add_test(${name} ${test_src} unit)
endforeach()
