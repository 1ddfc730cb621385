# params: header-only parameter descriptors (key, member, unit, default, range, doc, enum names)
# that dem/, drillstring/ and coupling/ publish for their parameter structs and the app builds
# its case tables from (docs/DESIGN.md §7). Depends on nothing but the standard library, so the
# physics libraries can share it without including each other.
add_library(drillsim_params INTERFACE)
add_library(drillsim::params ALIAS drillsim_params)
target_include_directories(drillsim_params INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_sources(drillsim_params INTERFACE
               $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include/drillsim/params/descriptor.hpp>)
set_target_properties(drillsim_params PROPERTIES EXPORT_NAME params)
