# drillstring: torsional–axial lumped drill-string physics (no file parsing, no HDF5).
file(GLOB DRILLSTRING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(drillsim_drillstring ${DRILLSTRING_SOURCES})
add_library(drillsim::drillstring ALIAS drillsim_drillstring)
target_include_directories(drillsim_drillstring PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(drillsim_drillstring
  PUBLIC Eigen3::Eigen
  PRIVATE drillsim::options Spectra::Spectra SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunmatrixband_shared SUNDIALS::sunlinsoldense_shared SUNDIALS::sunlinsolband_shared
          SUNDIALS::sunnonlinsolfixedpoint_shared Boost::headers)
