"""Built-in plugin `sim`: a simulated stand, module and level backed by estimator.simulate."""
