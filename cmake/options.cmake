# Interface target carrying warnings and sanitizer flags for every drillsim target.
add_library(drillsim_options INTERFACE)
add_library(drillsim::options ALIAS drillsim_options)
set_target_properties(drillsim_options PROPERTIES EXPORT_NAME options)
target_compile_options(drillsim_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion)
if(DRILLSIM_SANITIZE)
  target_compile_options(drillsim_options INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(drillsim_options INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=undefined)
endif()

# drillsim_add_library(<module> <sources>...): the static library drillsim_<module> with the
# alias drillsim::<module>, its include/ folder as public headers (build and install tree), and
# the exported name drillsim::<module>.
function(drillsim_add_library module)
  add_library(drillsim_${module} ${ARGN})
  add_library(drillsim::${module} ALIAS drillsim_${module})
  target_include_directories(drillsim_${module} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  set_target_properties(drillsim_${module} PROPERTIES EXPORT_NAME ${module})
endfunction()
