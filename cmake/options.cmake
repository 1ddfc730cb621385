# Interface target carrying warnings and sanitizer flags for every drillsim target.
add_library(drillsim_options INTERFACE)
add_library(drillsim::options ALIAS drillsim_options)
target_compile_options(drillsim_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion)
if(DRILLSIM_SANITIZE)
  target_compile_options(drillsim_options INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(drillsim_options INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=undefined)
endif()
