// Protocol identity (see version.h).
#include "faep/proto/version.h"
