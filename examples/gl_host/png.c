/* png.c: see png.h. References: PNG (ISO/IEC 15948), zlib (RFC 1950), deflate (RFC 1951). */
#include "png.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- a growable byte buffer with an LSB-first bit writer (deflate's bit order) -------------- */

typedef struct Out {
    uint8_t *data;
    size_t len, cap;
    uint32_t bits; /* pending bits, LSB first */
    int nbits;
    int failed;
} Out;

static void put_byte(Out *o, uint8_t b)
{
    if (o->failed)
        return;
    if (o->len == o->cap) {
        size_t cap = o->cap ? 2 * o->cap : 1 << 16;
        uint8_t *p = realloc(o->data, cap);
        if (p == NULL) {
            o->failed = 1;
            return;
        }
        o->data = p;
        o->cap = cap;
    }
    o->data[o->len++] = b;
}

static void put_bits(Out *o, uint32_t value, int count) /* count <= 16 */
{
    o->bits |= value << o->nbits;
    o->nbits += count;
    while (o->nbits >= 8) {
        put_byte(o, (uint8_t)o->bits);
        o->bits >>= 8;
        o->nbits -= 8;
    }
}

/* Huffman codes are sent most significant bit first: reverse, then send LSB first. */
static void put_code(Out *o, uint32_t code, int count)
{
    uint32_t r = 0;
    int i;
    for (i = 0; i < count; i++)
        r |= ((code >> i) & 1u) << (count - 1 - i);
    put_bits(o, r, count);
}

static void put_be32(Out *o, uint32_t v)
{
    put_byte(o, (uint8_t)(v >> 24));
    put_byte(o, (uint8_t)(v >> 16));
    put_byte(o, (uint8_t)(v >> 8));
    put_byte(o, (uint8_t)v);
}

/* ---- deflate, fixed Huffman codes (RFC 1951, 3.2.6) ------------------------------------------ */

static void put_literal_or_length(Out *o, unsigned v) /* 0..287 */
{
    if (v < 144)
        put_code(o, 0x30 + v, 8);
    else if (v < 256)
        put_code(o, 0x190 + (v - 144), 9);
    else if (v < 280)
        put_code(o, v - 256, 7);
    else
        put_code(o, 0xC0 + (v - 280), 8);
}

static const uint16_t LENGTH_BASE[29] = {3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
                                         31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
static const uint8_t LENGTH_EXTRA[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                         2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
static const uint16_t DIST_BASE[30] = {1,    2,    3,    4,    5,    7,     9,     13,    17,  25,
                                       33,   49,   65,   97,   129,  193,   257,   385,   513, 769,
                                       1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
static const uint8_t DIST_EXTRA[30] = {0, 0, 0, 0, 1, 1, 2, 2,  3,  3,  4,  4,  5,  5,  6,
                                       6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};

static void put_match(Out *o, unsigned length, unsigned distance)
{
    int c = 28;
    while (LENGTH_BASE[c] > length)
        c--;
    put_literal_or_length(o, 257 + (unsigned)c);
    put_bits(o, length - LENGTH_BASE[c], LENGTH_EXTRA[c]);
    c = 29;
    while (DIST_BASE[c] > distance)
        c--;
    put_code(o, (uint32_t)c, 5);
    put_bits(o, distance - DIST_BASE[c], DIST_EXTRA[c]);
}

static size_t match_length(const uint8_t *d, size_t n, size_t i, size_t distance)
{
    size_t len = 0;
    if (distance == 0 || distance > i || distance > 32768)
        return 0;
    while (len < 258 && i + len < n && d[i + len] == d[i + len - distance])
        len++;
    return len;
}

/* One final fixed-code block; matches only at distance `left` and `up` (overlaps are allowed). */
static void deflate_fixed(Out *o, const uint8_t *d, size_t n, size_t left, size_t up)
{
    size_t i = 0;
    put_bits(o, 1, 1); /* BFINAL */
    put_bits(o, 1, 2); /* BTYPE = 01, fixed Huffman codes */
    while (i < n) {
        size_t a = match_length(d, n, i, left), b = match_length(d, n, i, up);
        size_t len = a >= b ? a : b;
        if (len >= 3) {
            put_match(o, (unsigned)len, (unsigned)(a >= b ? left : up));
            i += len;
        } else {
            put_literal_or_length(o, d[i]);
            i++;
        }
    }
    put_literal_or_length(o, 256); /* end of block */
    if (o->nbits > 0)
        put_bits(o, 0, 8 - o->nbits); /* pad to a byte */
}

/* ---- checksums ------------------------------------------------------------------------------ */

static uint32_t crc32_update(uint32_t crc, const uint8_t *p, size_t n)
{
    static uint32_t table[256];
    static int ready = 0;
    size_t i;
    if (!ready) {
        uint32_t k, c;
        int j;
        for (k = 0; k < 256; k++) {
            c = k;
            for (j = 0; j < 8; j++)
                c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
            table[k] = c;
        }
        ready = 1;
    }
    crc = ~crc;
    for (i = 0; i < n; i++)
        crc = table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
    return ~crc;
}

static uint32_t adler32(const uint8_t *p, size_t n)
{
    uint32_t a = 1, b = 0;
    size_t i;
    for (i = 0; i < n; i++) {
        a = (a + p[i]) % 65521u;
        b = (b + a) % 65521u;
    }
    return (b << 16) | a;
}

/* ---- the file --------------------------------------------------------------------------------- */

static void put_chunk(Out *o, const char type[4], const uint8_t *data, size_t len)
{
    size_t start;
    put_be32(o, (uint32_t)len);
    start = o->len;
    put_byte(o, (uint8_t)type[0]);
    put_byte(o, (uint8_t)type[1]);
    put_byte(o, (uint8_t)type[2]);
    put_byte(o, (uint8_t)type[3]);
    while (len-- > 0)
        put_byte(o, *data++);
    if (!o->failed)
        put_be32(o, crc32_update(0, o->data + start, o->len - start));
}

int png_write_rgb(const char *path, const uint8_t *rgb, uint32_t width, uint32_t height)
{
    static const uint8_t signature[8] = {137, 'P', 'N', 'G', '\r', '\n', 26, '\n'};
    const size_t row = 1 + 3 * (size_t)width; /* filter byte (0, none) + RGB */
    const size_t raw_len = row * height;
    uint8_t *raw = malloc(raw_len > 0 ? raw_len : 1);
    uint8_t ihdr[13];
    Out z = {0}, file = {0};
    FILE *f;
    size_t y, i;
    int ok;

    if (raw == NULL)
        return -1;
    for (y = 0; y < height; y++) {
        raw[y * row] = 0;
        memcpy(raw + y * row + 1, rgb + y * 3 * (size_t)width, 3 * (size_t)width);
    }

    put_byte(&z, 0x78); /* zlib: deflate, 32 KiB window */
    put_byte(&z, 0x01); /* no dictionary, fastest; (0x78 * 256 + 0x01) % 31 == 0 */
    deflate_fixed(&z, raw, raw_len, 3, row);
    put_be32(&z, adler32(raw, raw_len));
    free(raw);

    for (i = 0; i < 4; i++) {
        ihdr[i] = (uint8_t)(width >> (24 - 8 * i));
        ihdr[4 + i] = (uint8_t)(height >> (24 - 8 * i));
    }
    ihdr[8] = 8;  /* bit depth */
    ihdr[9] = 2;  /* colour type: RGB */
    ihdr[10] = 0; /* deflate */
    ihdr[11] = 0; /* adaptive filtering (every row uses filter 0) */
    ihdr[12] = 0; /* not interlaced */
    for (i = 0; i < sizeof signature; i++)
        put_byte(&file, signature[i]);
    put_chunk(&file, "IHDR", ihdr, sizeof ihdr);
    if (!z.failed)
        put_chunk(&file, "IDAT", z.data, z.len);
    put_chunk(&file, "IEND", NULL, 0);
    free(z.data);
    if (z.failed || file.failed) {
        free(file.data);
        errno = ENOMEM;
        return -1;
    }

    f = fopen(path, "wb");
    if (f == NULL) {
        free(file.data);
        return -1;
    }
    ok = fwrite(file.data, 1, file.len, f) == file.len;
    ok = (fclose(f) == 0) && ok;
    free(file.data);
    return ok ? 0 : -1;
}
