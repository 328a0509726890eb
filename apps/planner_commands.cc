// aeroscan commands of planner: plan, verify, coverage.
#include "apps/cli_common.h"

namespace aeroscan::apps {

void AddPlannerCommands(CLI::App& app) { (void)app; }

}  // namespace aeroscan::apps
