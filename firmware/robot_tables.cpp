// The one translation unit that holds the generated tables.
#include "robot.h"
#include "scpg_robot_tables.h"
