# drillstring: torsional–axial lumped drill-string physics (no file parsing, no HDF5).
set(DRILLSTRING_SOURCES
  src/bit_rock.cpp
  src/cvode_integrator.cpp
  src/dopri_integrator.cpp
  src/integrator.cpp
  src/metrics.cpp
  src/stability.cpp
  src/string_model.cpp
  src/system.cpp
  src/time_domain.cpp
  src/yield.cpp)
drillsim_add_library(drillstring ${DRILLSTRING_SOURCES})
target_link_libraries(drillsim_drillstring
  PUBLIC Eigen3::Eigen drillsim::params
  PRIVATE drillsim::options Spectra::Spectra SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunmatrixband_shared SUNDIALS::sunlinsoldense_shared SUNDIALS::sunlinsolband_shared
          SUNDIALS::sunnonlinsolfixedpoint_shared Boost::headers)
