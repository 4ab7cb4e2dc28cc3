#include "bftsmpc/common/result.hpp"
#include "bftsmpc/common/check.hpp"
#include "bftsmpc/common/clock.hpp"
#include "bftsmpc/common/stats.hpp"
