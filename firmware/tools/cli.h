/* cli.h - option parsing helpers shared by the tools: every numeric option
 * is range checked and a bad one is reported in one line naming the
 * program, the option and the allowed range. */
#ifndef DOPPEL_TOOLS_CLI_H
#define DOPPEL_TOOLS_CLI_H

/* Parses s as a long in [lo, hi]; on error prints a message and returns -1. */
int cli_long(const char *prog, const char *opt, const char *s, long lo, long hi, long *out);
/* Parses s as a finite double in [lo, hi]. */
int cli_double(const char *prog, const char *opt, const char *s, double lo, double hi, double *out);

/* One line for what getopt_long refused (call it with opterr = 0 and an
 * optstring starting with ':'): c is what getopt_long returned (':' = a
 * value is missing, '?' = unknown), arg the word it refused
 * (argv[optind - 1]). Prints "prog: ARG: unknown option (see --help)" or
 * "prog: ARG: needs a value (see --help)". */
void cli_bad_option(const char *prog, int c, const char *arg);

#endif
