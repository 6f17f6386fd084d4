// The omgidl schema a recording stores for the stack's types: idl/iac.idl
// with the XCDR2 delimiter header (DHEADER) of every sequence of a
// non-primitive type spelt out as a field, so that Foxglove's reader
// (@foxglove/omgidl-serialization) decodes the bytes Cyclone writes.
// docs/mcap.md ("The schema") says why: DDS-XTypes 1.3, 7.4.3.5.3, puts a
// DHEADER before a sequence whose elements are not primitive, Cyclone
// writes it, Foxglove's reader does not read it.
#pragma once

#include <string>

namespace iac::dds {

// `idl` with, before each member `sequence<T> name;` (or `sequence<T, N>`)
// whose T is not a primitive type (boolean, octet, char, wchar, the
// (u)intN, short, long, float, double), a member `uint32 name_dheader;`
// that takes the sequence's DHEADER. Everything else is kept as written.
std::string WithSequenceDheaders(const std::string& idl);

// WithSequenceDheaders(StackIdl()): the `data` of every stack schema.
const std::string& StackRecordingIdl();

}  // namespace iac::dds
