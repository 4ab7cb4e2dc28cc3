#pragma once
// Umbrella header of bftsmpc_belief: belief-function opinions, combination, transforms,
// constraint tightening and the per-method risk mapping. See docs/belief.md.

#include "bftsmpc/belief/combination.hpp"
#include "bftsmpc/belief/frame.hpp"
#include "bftsmpc/belief/fusion.hpp"
#include "bftsmpc/belief/mass_function.hpp"
#include "bftsmpc/belief/measures.hpp"
#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/belief/tightening.hpp"
#include "bftsmpc/belief/transforms.hpp"
