#include "common/dds/recording_idl.h"

#include <regex>
#include <set>

#include "common/dds/raw.h"

namespace iac::dds {
namespace {

// The element types that Cyclone (is_dheader_needed in dds_cdrstream.c)
// and DDS-XTypes 1.3 serialize without a DHEADER before the sequence.
bool IsPrimitive(const std::string& t) {
  static const std::set<std::string> kPrimitive = {
      "boolean", "octet",  "char",  "wchar",  "int8",  "uint8", "int16", "uint16",
      "int32",   "uint32", "int64", "uint64", "short", "long",  "float", "double"};
  return kPrimitive.count(t) > 0;
}

}  // namespace

std::string WithSequenceDheaders(const std::string& idl) {
  // indent, element type, optional bound, member name.
  static const std::regex kMember(
      R"((^|\n)([ \t]*)sequence<\s*([A-Za-z_][\w:]*)\s*(,\s*\w+\s*)?>\s*(\w+)\s*;)");
  std::string out;
  auto begin = idl.cbegin();
  for (std::sregex_iterator it(idl.begin(), idl.end(), kMember), end; it != end; ++it) {
    const std::smatch& m = *it;
    out.append(begin, m[0].first);
    out += m[1].str();
    if (!IsPrimitive(m[3].str())) {
      out += m[2].str() + "uint32 " + m[5].str() + "_dheader;  // XCDR2 DHEADER of `" + m[5].str() +
             "` (docs/mcap.md)\n";
    }
    out.append(m[1].second, m[0].second);
    begin = m[0].second;
  }
  out.append(begin, idl.cend());
  return out;
}

const std::string& StackRecordingIdl() {
  static const std::string text = WithSequenceDheaders(StackIdl());
  return text;
}

}  // namespace iac::dds
