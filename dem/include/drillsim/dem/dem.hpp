#pragma once
// Umbrella header of the DEM library.
#include "drillsim/dem/cutting.hpp"
#include "drillsim/dem/error.hpp"
#include "drillsim/dem/generator.hpp"
#include "drillsim/dem/laws.hpp"
#include "drillsim/dem/particles.hpp"
#include "drillsim/dem/pressure.hpp"
#include "drillsim/dem/random.hpp"
#include "drillsim/dem/simulation.hpp"
#include "drillsim/dem/specimen.hpp"
#include "drillsim/dem/stress.hpp"
#include "drillsim/dem/walls.hpp"
