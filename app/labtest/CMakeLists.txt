# labtest: single-cutter lab-test evaluation (filtering, noise statistics, area of cut,
# regression; GSL) and the record readers (CSV, HDF5). No dependency on the case/output layer,
# so that other tools can use it; its unit tests are tests/labtest/.
find_package(GSL 2.5 REQUIRED)
set(LABTEST_SOURCES
  src/analysis.cpp
  src/geometry.cpp
  src/record.cpp
  src/signal.cpp
  src/stats.cpp)
drillsim_add_library(labtest ${LABTEST_SOURCES})
target_link_libraries(drillsim_labtest PUBLIC Eigen3::Eigen
                      PRIVATE GSL::gsl drillsim::h5 drillsim::util drillsim::options)
