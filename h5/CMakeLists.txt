# h5: the one HDF5 layer of drillsim's files (run outputs, force maps, specimens, snapshots, test
# records): RAII handles over the HDF5 C API, datasets with unit and doc attributes, attributes,
# reading back, and files written as a temporary and renamed into place. The physics libraries
# never use it (docs/DESIGN.md): the app and labtest do.
set(HDF5_PREFER_PARALLEL OFF)
find_package(HDF5 REQUIRED COMPONENTS C)
set(H5_SOURCES
  src/h5.cpp)
drillsim_add_library(h5 ${H5_SOURCES})
# The header names hid_t, so HDF5's headers are public; its library links with it.
target_include_directories(drillsim_h5 PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(drillsim_h5 PUBLIC ${HDF5_DEFINITIONS})
target_link_libraries(drillsim_h5 PUBLIC ${HDF5_C_LIBRARIES} PRIVATE drillsim::options)
