"""Several modules in one run (issue 17): the session format, its simulation, the joint
dynamic estimate (the shared stand errors fused from every module's filter) and its bound."""
