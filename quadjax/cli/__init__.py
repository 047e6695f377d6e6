"""The command-line programs: ``quadjax-train`` (`quadjax.cli.train`) and ``quadjax-evaluate``
(`quadjax.cli.evaluate`); ``quadjax-export`` and ``quadjax-bench`` are `quadjax.export` and `quadjax.bench`."""
