// The mission formats' XML (KML, DJI WPML) as a tree of elements, parsed by
// tinyxml2, and the escaping their writers need. Comments, processing
// instructions and a plain DOCTYPE are skipped; a DOCTYPE with an internal
// subset, any entity but the five XML ones, and nesting deeper than
// tinyxml2's limit (100) are refused: a mission file never needs them, and
// refusing them keeps the reader safe on hostile input (it is fuzzed, see
// bench/fuzz/).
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
// of the first error.
std::unique_ptr<Element> Parse(const std::string& text, const std::string& source);

// Escapes &, <, >, " for text and attribute values.
std::string Escape(const std::string& text);

}  // namespace aeroscan::drone_io::xml
