// trustfly-trust-fit: least-squares fit of α_h^P, α_h^+, α_h^- from a performance/trust log.
#include "trustfly/trust/fit.hpp"

int main(int argc, char** argv) { return trustfly::trust::runFitCli(argc, argv); }
