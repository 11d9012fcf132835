"""Each FMU's documentation/index.html carries what a user of the FMU alone needs: the
equations, the trigger rules, every variable of its modelDescription.xml, and an example
that runs."""
import html
import os
import re
import zipfile

import pytest
from fmpy import read_model_description


def index_html(fmu):
    with zipfile.ZipFile(fmu) as z:
        return z.read("documentation/index.html").decode()


@pytest.fixture(params=["etsmc", "lti_plant"])
def fmu(request, etsmc_fmu, plant_fmu):
    return {"etsmc": etsmc_fmu, "lti_plant": plant_fmu}[request.param]


def test_every_variable_is_documented(fmu):
    doc = html.unescape(index_html(fmu))
    for v in read_model_description(str(fmu)).modelVariables:
        assert f"<code>{v.name}</code>" in doc, v.name


def test_controller_page_has_the_equations_and_the_rules(etsmc_fmu):
    doc = html.unescape(index_html(etsmc_fmu))
    for eq in ["(6)", "(7)", "(8)", "(9)", "(13)", "(14)", "(16)", "(17)-(19)"]:
        assert eq in doc, eq
    for rule in ["periodic", "outputSampling", "estimateSampling", "intermittent"]:
        assert f"<code>{rule}</code>" in doc, rule
    assert "Model Exchange" in doc and "Co-Simulation" in doc
    assert "SPEC" not in doc and "shared/" not in doc


def test_the_example_runs(fmu, tmp_path):
    doc = index_html(fmu)
    code = html.unescape(re.search(r"<h2>Example \(fmpy\)</h2>\s*<pre>(.*?)</pre>", doc, re.S).group(1))
    name = os.path.basename(str(fmu))
    assert f"'{name}'" in code
    os.symlink(fmu, tmp_path / name)
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        namespace = {}
        exec(compile(code, "index.html example", "exec"), namespace)
    finally:
        os.chdir(cwd)
    assert "result" in namespace and len(namespace["result"]) > 100
