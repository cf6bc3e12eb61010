// SimGrid settings ("name:value", from --cfg or a platform's <config>)
// checked before SimGrid reads them: SimGrid 3.32 hangs, aborts or crashes
// on some values (a precision of 0 or below, a network model pwsim cannot
// run on, a tiny actor stack), and names neither the setting nor where it
// came from on others. A setting pwsim has no rule for is left to SimGrid.
#pragma once

#include <string>

namespace pwsim {

// InputError "WHERE: NAME = 'VALUE' ..." when pwsim knows the value to be
// one SimGrid cannot run with.
void check_simgrid_setting(const std::string& name, const std::string& value, const std::string& where);

// "name:value" split and checked as above; InputError naming `where` when
// there is no ':' or no name.
void check_simgrid_cfg(const std::string& setting, const std::string& where);

} // namespace pwsim
