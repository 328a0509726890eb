// libFuzzer harness for one mission importer, chosen at compile time with
// -DAEROSCAN_FUZZ_FORMAT=<qgc|wpl|litchi|dji|kml|geojson|xml|photo>. The
// importer may throw aeroscan::Error (a clear message for bad input); any
// other exception, crash or sanitizer report is a bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include "base/error.h"
#include "drone_io/mission_format.h"
#include "drone_io/photo_metadata.h"
#include "drone_io/xml_tree.h"

#define AEROSCAN_STR2(x) #x
#define AEROSCAN_STR(x) AEROSCAN_STR2(x)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const std::string format = AEROSCAN_STR(AEROSCAN_FUZZ_FORMAT);
  try {
    if (format == "xml") {
      aeroscan::drone_io::xml::Parse(bytes, "fuzz.xml");
    } else if (format == "photo") {
      static const std::string path =
          "/tmp/aeroscan_fuzz_photo_" + std::to_string(getpid()) + ".jpg";
      std::ofstream(path, std::ios::binary) << bytes;
      aeroscan::drone_io::ReadPhotoMetadata(path);
    } else {
      // The whole import: parse, altitude references (EGM96), ENU.
      aeroscan::drone_io::ImportMissionFromBytes(
          bytes, aeroscan::drone_io::ParseMissionFormat(format), "fuzz." + format);
    }
  } catch (const aeroscan::Error&) {
    // Refused with a message: the expected outcome for bad input.
  }
  return 0;
}
