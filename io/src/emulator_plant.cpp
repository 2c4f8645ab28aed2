#include "rigmpc/io/emulator_plant.hpp"
