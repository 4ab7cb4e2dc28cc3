/* A foreign "libpardiso.so" for test_planner_foreign_pardiso: the PARDISO entry points Ipopt's
 * loader looks for, failing every call, and no bftsmpc_kkt_ldlt_abi. Put first on LD_LIBRARY_PATH
 * it stands in for a real PARDISO installation that shadows ours. */
void pardisoinit(void* pt, const int* mtype, const int* solver, int* iparm, double* dparm, int* error) {
  (void)pt, (void)mtype, (void)solver, (void)iparm, (void)dparm;
  if (error) *error = -1;
}
void pardiso(void** pt, const int* maxfct, const int* mnum, const int* mtype, const int* phase, const int* n,
             const double* a, const int* ia, const int* ja, const int* perm, const int* nrhs, int* iparm,
             const int* msglvl, double* b, double* x, int* error, double* dparm) {
  (void)pt, (void)maxfct, (void)mnum, (void)mtype, (void)phase, (void)n, (void)a, (void)ia, (void)ja, (void)perm;
  (void)nrhs, (void)iparm, (void)msglvl, (void)b, (void)x, (void)dparm;
  if (error) *error = -1;
}
void pardiso_ipopt_newinterface(void) {}
