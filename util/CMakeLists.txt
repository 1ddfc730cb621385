# util: header-only helpers that the app, labtest and coupling share (number formats of
# messages and attributes, join, hashes, linspace), so that each is written once. Standard
# library and Eigen only.
add_library(drillsim_util INTERFACE)
add_library(drillsim::util ALIAS drillsim_util)
target_include_directories(drillsim_util INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_sources(drillsim_util INTERFACE
               $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include/drillsim/util/text.hpp>
               $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include/drillsim/util/linspace.hpp>)
target_link_libraries(drillsim_util INTERFACE Eigen3::Eigen)
set_target_properties(drillsim_util PROPERTIES EXPORT_NAME util)
