#include "divsnav/daemon/route_store.h"
