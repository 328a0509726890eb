// aeroscan commands of stereo: stereo, stereo-eval.
#include "apps/cli_common.h"

namespace aeroscan::apps {

void AddStereoCommands(CLI::App& app) { (void)app; }

}  // namespace aeroscan::apps
