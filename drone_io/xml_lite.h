// A small XML reader and writer helpers for the mission formats (KML, DJI
// WPML). Reads elements, attributes, text and CDATA; skips comments,
// processing instructions and DOCTYPE. No DTDs, no external entities: a
// mission file never needs them, and refusing them keeps the reader safe on
// hostile input (it is fuzzed, see bench/fuzz/).
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace aeroscan::drone_io::xml {

struct Element {
  std::string name;  // qualified, as written ("wpml:index")
  std::vector<std::pair<std::string, std::string>> attributes;
  std::string text;  // concatenated character data directly inside
  int line = 0;      // where the start tag is
  std::vector<std::unique_ptr<Element>> children;

  // Name without its namespace prefix ("index" for "wpml:index").
  std::string LocalName() const;
  // First child whose local name is `local`, or nullptr.
  const Element* Child(const std::string& local) const;
  // Every child with that local name.
  std::vector<const Element*> Children(const std::string& local) const;
  // Every descendant with that local name, depth first, in document order.
  void Find(const std::string& local, std::vector<const Element*>& out) const;
  // Text with surrounding white space removed.
  std::string Trimmed() const;
};

// Parses a whole document; throws BadInputError naming `source` and the line
// of the first error. Nesting deeper than 256 elements is refused.
std::unique_ptr<Element> Parse(const std::string& text, const std::string& source);

// Escapes &, <, >, " for text and attribute values.
std::string Escape(const std::string& text);

}  // namespace aeroscan::drone_io::xml
