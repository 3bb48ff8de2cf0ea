/*
 * png.h: a minimal PNG writer for 8-bit RGB images, no dependencies (gl_host's screenshots).
 *
 * Deflate with the fixed Huffman codes of RFC 1951 and an LZ77 that only looks at two places: the
 * pixel to the left (distance 3) and the pixel above (distance = the row's bytes). That is enough
 * for rendered frames, which are mostly flat background: an 800 x 600 frame of the gl_host scene
 * is a few hundred kilobytes instead of 1.4 MB stored.
 */
#ifndef GL_HOST_PNG_H
#define GL_HOST_PNG_H

#include <stddef.h>
#include <stdint.h>

/* Writes rgb (width * height * 3 bytes, row 0 at the top) to path. Returns 0, or -1 with errno. */
int png_write_rgb(const char *path, const uint8_t *rgb, uint32_t width, uint32_t height);

#endif
