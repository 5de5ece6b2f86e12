/* Decimal and hexadecimal floating-point numbers to double without the C
 * library's strtod, which allocates on newlib. Exact where it answers: a hex
 * float (C99 %a, what a host writes for the target) is exact by construction;
 * a decimal with at most 15 significant digits and a power of ten up to 22 is
 * one correctly rounded IEEE multiply or divide of two exact doubles
 * (Clinger's fast path), so it equals strtod bit for bit. Any other decimal
 * goes to strtod where the platform has one (FW_NO_STRTOD undefined) and is
 * refused where it has not. */
#ifndef FW_NUMBER_H
#define FW_NUMBER_H

/* Parses a number at s (optional sign, then decimal or 0x hex, optional
 * exponent). Returns 0 and sets *out and *end (the first character after it),
 * or -1: no number, out of range, or not exact without strtod. */
int fw_parse_double(const char *s, const char **end, double *out);

#endif
