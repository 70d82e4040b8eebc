# lcmtypes
