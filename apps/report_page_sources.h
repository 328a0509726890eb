// The demo report's page as aeroscan writes it: web/src/report.html (the
// report's index.html) and web/src/report_page.js (which draws the page from
// report_data.js), compiled in by CMake so the binary needs no source tree.
#pragma once

namespace aeroscan::apps::web {

extern const char kReportHtml[];
extern const char kReportPageJs[];

}  // namespace aeroscan::apps::web
