// Byte offsets of QuadratureEdges<int16_t, uint16_t> (core/quadrature.h) for the
// assembly interrupt handlers; encoders.cpp checks them against the struct.
#pragma once
#define MT_EDGES_COUNT 0     /* int16_t, little-endian */
#define MT_EDGES_STAMP 2     /* uint16_t: clock_ticks() low 16 bits of the latest counted edge */
#define MT_EDGES_POSITION 4  /* uint8_t: quadrature_position() of the latest levels */
#define MT_EDGES_ERRORS 5    /* uint8_t: illegal transitions, saturating at 255 */
#define MT_EDGES_SIZE 6
