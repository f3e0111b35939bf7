// The consumer's own util/error.h: a header sbv's must not reach.
#pragma once

#error "an sbv header included the consumer's util/error.h"
