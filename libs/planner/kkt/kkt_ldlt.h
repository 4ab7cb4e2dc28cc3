#ifndef BFTSMPC_KKT_LDLT_H_
#define BFTSMPC_KKT_LDLT_H_
/* libpardiso.so of this project: the PARDISO 4.x entry points that Ipopt 3.11's linear-solver
 * loader looks up (pardisoinit, pardiso, pardiso_ipopt_newinterface), implemented with Eigen's
 * sparse LDL^T (SimplicialLDLT, AMD ordering, no pivoting). It is NOT PARDISO: it supports only
 * what Ipopt's PardisoSolverInterface uses (mtype -2, phases 11/22/33/-1 and their combinations,
 * one factor, nrhs >= 1). See docs/planner.md ("Linear solver").
 *
 * Why the file and soname are "libpardiso.so": Ipopt 3.11's AlgorithmBuilder always calls
 * LSL_loadPardisoLib(NULL, ...), i.e. dlopen("libpardiso.so"), whatever the caller loaded before.
 * glibc answers that dlopen with an already loaded object whose DT_SONAME is "libpardiso.so", so
 * linking this library into the executable (DT_NEEDED, found through the build RUNPATH) makes
 * Ipopt get exactly this object without any search of the file system. */

#ifdef __cplusplus
extern "C" {
#endif

/** Identifies this implementation (ABI version of the entry points below, currently 2). The
 * planner looks it up with dlsym in the object dlopen("libpardiso.so") returns (a foreign
 * PARDISO library lacks it); its reference to `pardiso` keeps the library in DT_NEEDED. */
int bftsmpc_kkt_ldlt_abi(void);

/** Layout of the matrices the calling thread analyses next (phase 1x): their last `dual_rows` rows
 * are constraint (dual) rows, the others primal. Ipopt's augmented system is ordered
 * [x, s, y_c, y_d], so its dual rows are the last m = n_c + n_d (the NLP's number of constraints,
 * also in Ipopt's restoration phase). With dual_rows > 0 the factorisation is the regularised
 * quasi-definite LDL^T (kkt_ldlt.cpp); 0 (the default) is the plain unpivoted LDL^T. The value
 * is per thread and is read once per analysis (a handle keeps the layout it was analysed with).
 * Returns the previous value; a negative value is ignored (only returns the current one). */
int bftsmpc_kkt_ldlt_set_dual_rows(int dual_rows);

/* The PARDISO >= 4.0 interface as Ipopt 3.11 calls it (ipfint = int). */
void pardisoinit(void* pt, const int* mtype, const int* solver, int* iparm, double* dparm, int* error);
void pardiso(void** pt, const int* maxfct, const int* mnum, const int* mtype, const int* phase, const int* n,
             const double* a, const int* ia, const int* ja, const int* perm, const int* nrhs, int* iparm,
             const int* msglvl, double* b, double* x, int* error, double* dparm);
/* Presence of this symbol tells Ipopt's loader to use the >= 4.0 signatures above. */
void pardiso_ipopt_newinterface(void);

#ifdef __cplusplus
}
#endif

#endif
