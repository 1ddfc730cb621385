# Code version = project version + git describe (when built from a checkout).
find_package(Git QUIET)
set(DRILLSIM_GIT_DESCRIBE "unknown")
if(GIT_FOUND AND EXISTS "${CMAKE_SOURCE_DIR}/.git")
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --abbrev=10
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE DRILLSIM_GIT_DESCRIBE
    OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT DRILLSIM_GIT_DESCRIBE)
    set(DRILLSIM_GIT_DESCRIBE "unknown")
  endif()
endif()
set(DRILLSIM_VERSION_STRING "${PROJECT_VERSION}+${DRILLSIM_GIT_DESCRIBE}")
