// aeroscan commands of drone_io: export, import-mission, import-photos.
#include "apps/cli_common.h"

namespace aeroscan::apps {

void AddMissionCommands(CLI::App& app) { (void)app; }

}  // namespace aeroscan::apps
